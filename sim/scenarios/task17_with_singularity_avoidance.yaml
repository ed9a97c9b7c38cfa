# Task 17 as the report builds it: Problem 2.5.7 = translational impedance + g
# + static projector N_s = I - J^T J+^T applied to -D_null dq and to the
# singularity-avoidance torque of Problems 2.5.5/2.5.6 on the report's measure
# m_kin = l1 l2 |sin q2| (generated complete_control_report; the sign of the
# avoidance term and its regularisation are corrected, docs/errata.md errata 5 and 8).
# Scenario (unstated in the report, chosen here): from q0 = [-90, -20, 90] deg
# the reachable target x_d = [0.8, 0] m makes the impedance transient swing q2
# from -20 deg through 0 (t ~ 0.33 s) and settle at +1.3 deg when k_s = 0
# (task17_without_singularity_avoidance.yaml). q2 = 0 is a singularity of the
# report's measure only: with q3 ~ 86 deg this arm's exact m stays >= 0.22.
# - m_threshold = 0.25 l1 l2 (Problem 2.5.5) = 0.25 (1/3 m)(1/3 m) = 1/36 m^2,
#   written out to double precision; a test checks it against the robot file.
#   It is 25 % of the report's m_kin maximum l1 l2, and 9.5 % of this arm's true
#   manipulability maximum 0.2927 m^2 (docs/errata.md erratum 15).
#   Avoidance acts while m_kin < m_threshold, i.e. |sin q2| < 0.25 (|q2| < 14.5 deg).
# - k_s = 1e-3 in U = k_s / (2 (m_kin^2 + eps)): the weakest decade that keeps
#   m_kin above half the threshold (0.125 l1 l2 = 0.0139 m^2, |q2| > 7.2 deg,
#   the bound the verdict and tests use); k_s = 1e-4 only keeps 0.011. The
#   avoidance torque (before N_s) is <= ~9 N m along the run and steps by ~5 N m
#   where it switches on (the report's piecewise U).
# - eps = 1e-6 m^4 (the report's 1e-6, moved to m_kin^2 so it is finite for
#   both signs of sin q2); it matters only for |sin q2| < ~0.1.
# - lam = 1e-3 m (the generated default): keeps J J^T + lam^2 I invertible at
#   any q; here the exact m stays >= 0.21 (det J J^T >= 0.04 m^4), so lam^2 =
#   1e-6 m^2 barely moves the projector (lam = 0 gives the same min m_kin).
# - K = 40 I, D = 15 I (Task 8's gains), D_null = 5 I (Task 16's).
# - dt = 1 ms: the same run at 0.1 ms gives min m_kin within 1e-5 m^2.
task: 17
title: Task 17 with singularity avoidance (report's 2.5.7, k_s = 1e-3)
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
  k_s: 1.0e-3
  m_threshold: 0.027777777777777776
  eps: 1.0e-6
  lam: 1.0e-3
figures: [joints, tcp_path, manipulability]
report:
  figure: "-"
  claim: "Singularity avoidance keeps the arm away from q2 = 0."
  stated: {threshold_fraction_of_l1_l2: 0.25}
