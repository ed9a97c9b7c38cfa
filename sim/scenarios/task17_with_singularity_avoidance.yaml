# Task 17: complete control of Problem 2.5.7 with singularity avoidance.
# Task 17 (scenario unstated in the report, chosen here): Task 8's unreachable
# target [0, 1.5] pulls the arm straight, into the singularity m = 0. The
# generated complete_control uses the exact manipulability m = sqrt(det(J J^T));
# its threshold is 25 % of that measure's maximum over q (0.2927 for this arm,
# a test checks it), i.e. 0.0732 - the report's "25 % of the maximum", applied
# to the exact measure. Near m = 0 the exact projector's Gram matrix J M^-1 J^T
# is singular, so lam = 0.01 damps it; eps = 1e-6 regularises m^2 in U.
# D_null = 5 I as in Task 16; k_s = 0.01 in U = k_s / (2 (m^2 + eps)).
task: 17
title: Task 17 with singularity avoidance (k_s = 0.01)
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
  claim: "Singularity avoidance keeps the arm away from the singularity (the report: away from q2 = 0)."
  stated: {threshold_fraction: 0.25}
