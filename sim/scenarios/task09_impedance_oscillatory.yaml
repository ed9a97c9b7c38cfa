# Task 9: Cartesian impedance to a reachable target for representative K, D.
task: 9
title: Cartesian impedance, K = 80 I, D = 5 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.2, -0.5]
  K: 80
  D: 5
figures: [tcp_pose, tcp_path]
report:
  figure: "3.13"
  claim: "K = 80 I, D = 5 I: overshoot and oscillations before it settles."
  stated: {response: oscillatory}
