# Task 9: Cartesian impedance to a reachable target for representative K, D.
task: 9
title: Cartesian impedance, K = 8 I, D = 20 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.2, -0.5]
  K: 8
  D: 20
figures: [tcp_pose, tcp_path]
report:
  figure: "3.14"
  claim: "K = 8 I, D = 20 I: over-damped, moves slowly to the target."
  stated: {response: overdamped}
