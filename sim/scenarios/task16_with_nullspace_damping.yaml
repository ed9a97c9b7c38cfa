# Task 16: translational impedance plus nullspace damping tau_0 = -N D_null dq.
# How the joint targets enter the translational controller (unstated): the
# TCP target is x_d = FK(q_d); K = 15 I and D = 4 I are the report's K_p, K_d
# on the 2 translational rows. complete_control with k_s = 0 and D_null = 0
# is exactly cartesian_impedance, so the runs differ only in D_null / projector.
# lam = 0: the exact projector (the configurations stay away from singularities).
task: 16
title: Task 16 with nullspace damping (dynamically consistent N)
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: complete_control
  q_d_deg: [-120, 45, -110]
  K: 15
  D: 4
  D_null: 5
  k_s: 0.0
  lam: 0.0
figures: [joints, tcp_path, torques]
report:
  figure: "3.22"
  claim: "With nullspace damping D = 5 I the joint angles converge smoothly without overshoot, much faster, without interfering with the TCP."
  stated: {joint_motion: converges}
