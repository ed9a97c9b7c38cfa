# Task 16 read in joint space (issue 12): the report gives 3 x 3 joint gains
# K_p = 15 I, K_d = 4 I and a joint target q_d, so the law is the joint PD of
# 2.2.1 with gravity compensation plus the nullspace damping of 2.5.3:
# tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq (joint_pd_nullspace_damping;
# _static: N = I - Jt^T Jpinv^T). Under this reading the joints are pulled to
# q_d itself; the Cartesian reading (x_d = FK(q_d)) is the task16_with*/without*
# runs, errata 12 and 13. Same start, target and gains as those runs.
# lam = 0: the exact projector (the configurations stay away from singularities).
task: 16
title: Task 16 in joint space, with the static projector of Problem 2.5.7
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: joint_pd_nullspace_damping_static
  q_d_deg: [-120, 45, -110]
  K_p: 15
  K_d: 4
  D_null: 5
  lam: 0.0
figures: [joints, tcp_path, torques]
report:
  figure: "3.22"
  claim: "(not in the report's figures) the static projector I - J^T J+^T of Problem 2.5.7."
  stated: {joint_motion: converges}
