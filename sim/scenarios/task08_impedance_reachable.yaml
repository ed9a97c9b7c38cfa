# Task 8: translational Cartesian impedance, tau = J^T (-K (x - x_d) - D dx) + g(q).
task: 8
title: Cartesian impedance to the reachable target [0, 0.5]
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [-90, -45, 0]
controller:
  type: cartesian_impedance
  x_d: [0.0, 0.5]
  K: 40
  D: 15
figures: [tcp_pose, tcp_path, joints]
report:
  figure: "3.12"
  claim: "The TCP reaches [0, 0.5] with a well-damped response; det J_base at rest = -0.1103."
  stated:
    det_jacobian: -0.1103
    jacobian: [[-0.5000, -0.4455, -0.1125], [-0.0000, 0.3289, 0.3138], [1.0, 1.0, 1.0]]
