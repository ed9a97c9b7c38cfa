# Task 17, variant on the exact measure: the reference run of
# task17_exact_measure_with_avoidance.yaml with k_s = 0 (see there). Without
# avoidance Task 8's unreachable target [0, 1.5] stretches the arm into the
# exact singularity q2 = q3 = 0.
task: 17
title: Task 17 on the exact measure, without avoidance (complete_control, k_s = 0)
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [-90, -45, 0]
controller:
  type: complete_control
  x_d: [0.0, 1.5]
  K: 40
  D: 15
  D_null: 5
  k_s: 0.0
  m_threshold: 0.0732
  eps: 1.0e-6
  lam: 0.01
figures: [joints, tcp_path, manipulability]
report:
  figure: "-"
  claim: "(reference run of our variant) without avoidance the arm stretches into the exact singularity."
  stated: {threshold_fraction: 0.25}
