# Task 16 with the operational-space law (an extension, not the report's law):
# tau = Jt^T Lambda (K (x_d - x) - D dx - Jt' dq + Jt M^-1 (C dq + b dq)) + g - N D_null dq.
# It cancels the task inertia and every velocity term, so in continuous time
# the TCP follows x'' = K (x_d - x) - D dx whatever the nullspace does: the
# law that makes the report's "without interfering" hold (erratum 12). Same
# start, target and gains as the report-law runs; b = the plant's joint damping.
task: 16
title: Task 16, operational-space law, D_null = 0 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: operational_space_control
  q_d_deg: [-120, 45, -110]
  K: 15
  D: 4
  D_null: 0
  lam: 0.0
figures: [joints, tcp_path, torques]
report:
  figure: "3.22"
  claim: "(not in the report) the operational-space law, without nullspace damping."
  stated: {joint_motion: oscillates}
