# Task 17 reference run: task17_with_singularity_avoidance.yaml (all choices
# explained there) with k_s = 0, i.e. the report's 2.5.7 with nullspace damping
# only. From q0 = [-90, -20, 90] deg the transient to x_d = [0.8, 0] m swings q2
# from -20 deg through 0 and it settles at +1.3 deg, m_kin = l1 l2 |sin q2|
# far below the threshold 0.25 l1 l2 = 1/36 m^2.
task: 17
title: Task 17 without singularity avoidance (report's 2.5.7, k_s = 0)
robot: ../../robots/planar3.yaml
duration: 6.0
dt: 0.001
q0_deg: [-90, -20, 90]
controller:
  type: complete_control_report
  x_d: [0.8, 0.0]
  K: 40
  D: 15
  D_null: 5
  k_s: 0.0
  m_threshold: 0.027777777777777776
  eps: 1.0e-6
  lam: 1.0e-3
figures: [joints, tcp_path, manipulability]
report:
  figure: "-"
  claim: "(reference run) without avoidance q2 passes through 0 and the arm settles near it."
  stated: {threshold_fraction_of_l1_l2: 0.25}
