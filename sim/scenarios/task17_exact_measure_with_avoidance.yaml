# Task 17, variant on the exact measure (ours, kept from the first Task 17 runs):
# complete_control with the dynamically consistent projector and the exact
# manipulability m = sqrt(det(Jt Jt^T)) (docs/errata.md erratum 4), not the report's
# l1 l2 |sin q2| (that is task17_with/without_singularity_avoidance.yaml).
# Task 8's unreachable target [0, 1.5] pulls the arm straight, into the exact
# singularity q2 = q3 = 0 (m = 0). Threshold: 25 % of this measure's maximum
# over q (0.2927 for this arm, a test checks it), i.e. 0.0732. Near m = 0 the
# projector's Gram matrix J M^-1 J^T is singular, so lam = 0.01 damps it;
# eps = 1e-6 regularises m^2 in U. D_null = 5 I as in Task 16; k_s = 0.01 in
# U = k_s / (2 (m^2 + eps)).
task: 17
title: Task 17 on the exact measure, with avoidance (complete_control, k_s = 0.01)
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
  k_s: 0.01
  m_threshold: 0.0732
  eps: 1.0e-6
  lam: 0.01
figures: [joints, tcp_path, manipulability]
report:
  figure: "-"
  claim: "(our variant) avoidance on the exact measure keeps the arm away from the exact singularity q2 = q3 = 0."
  stated: {threshold_fraction: 0.25}
