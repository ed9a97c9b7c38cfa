# Task 5: joint PD with gravity compensation, tau = -K_p (q - q_d) - K_d dq + g(q).
task: 5
title: Joint PD + gravity compensation, K_p = 50 I, K_d = 180 I
robot: ../../robots/planar3.yaml
duration: 10.0
# dt = 0.1 ms: the controller holds tau over a step, and sampled damping is
# stable only for K_d dt / lambda_min(M) < 2; lambda_min(M) = 0.019 kg m^2 at
# q0, so K_d = 100 and 180 need dt < 0.4 ms (all Task 5/6 runs use 0.1 ms).
dt: 0.0001
q0_deg: [90, -45, 0]
controller:
  type: joint_pd
  q_d_deg: [-165, 45, -60]
  K_p: 50
  K_d: 180
figures: [joints, torques]
report:
  figure: "3.6"
  claim: "K_p = 50 I, K_d = 180 I: over-damped: no overshoot, slow transient, lower torque spikes."
  stated: {response: overdamped}
