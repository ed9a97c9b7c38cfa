# Task 9: Cartesian impedance to a reachable target for representative K, D.
task: 9
title: Cartesian impedance, K = 40 I, D = 50 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.2, -0.5]
  K: 40
  D: 50
figures: [tcp_pose, tcp_path]
report:
  figure: "3.15"
  claim: "K = 40 I, D = 50 I: critically damped, reaches the target fastest without oscillating."
  stated: {response: critically_damped}
