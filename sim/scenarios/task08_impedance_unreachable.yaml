# Task 8: the same controller commanded to [0, 1.5], outside the 1 m reach.
task: 8
title: Cartesian impedance to the unreachable target [0, 1.5]
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [-90, -45, 0]
controller:
  type: cartesian_impedance
  x_d: [0.0, 1.5]
  K: 40
  D: 15
figures: [tcp_pose, tcp_path, joints, manipulability]
report:
  figure: "3.11"
  claim: "No instability; J_base at rest is not singular, det = -0.0153 (close to singular)."
  stated:
    det_jacobian: -0.0153
    jacobian: [[0.4828, 0.1494, -0.0863], [-0.5577, -0.5577, -0.3220], [1.0, 1.0, 1.0]]
