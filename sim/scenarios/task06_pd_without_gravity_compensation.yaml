# Task 6: the well-damped PD of Task 5 (K_p = 150 I, K_d = 100 I) without
# the + g(q) term. At rest K_p (q_d - q_ss) = g(q_ss): a steady-state error.
# 20 s: the slowest closed-loop pole (~ K_p / K_d) decays to < 1e-9 rad.
task: 6
title: Joint PD without gravity compensation
robot: ../../robots/planar3.yaml
duration: 20.0
# dt = 0.1 ms: the controller holds tau over a step, and sampled damping is
# stable only for K_d dt / lambda_min(M) < 2; lambda_min(M) = 0.019 kg m^2 at
# q0, so K_d = 100 and 180 need dt < 0.4 ms (all Task 5/6 runs use 0.1 ms).
dt: 0.0001
q0_deg: [90, -45, 0]
controller:
  type: joint_pd_uncompensated
  q_d_deg: [-165, 45, -60]
  K_p: 150
  K_d: 100
figures: [joints, torques]
report:
  figure: "-"
  claim: "Without gravity compensation a steady-state error appears and the torque demand grows."
  stated: {}
