# Task 11: Task 10 (wall) with band-limited white noise on the measured q and dq
# (the report's settings: power 1e-4 on q, 1e-7 on dq, sample time 0.1 s, seed
# 23341; our generator is seeded numpy, not Simulink's). The observer keeps
# Task 10's K_I = 10 I ("same conditions as in Task 10").
# Unstated in the report, chosen here: the Cartesian gains are Task 9's
# critically damped set (K = 40 I, D = 50 I; Task 9 starts from the same q0).
# Wall contact: one-sided spring-damper on the penetration depth,
# k = 5e4 N/m, c = 300 N s/m (about 0.7 of critical damping for ~1 kg at the
# TCP; omega dt ~ 0.2 at dt = 1 ms, well inside RK4's stability region).
task: 11
title: Observer under measurement noise, K_I = 10 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.5, 0.5]
  K: 40
  D: 50
observer: {K_I: 10}
wall:
  point: [-0.2, 0.0]
  normal: [1.0, 0.0]
  stiffness: 50000.0
  damping: 300.0
noise:
  seed: 23341
  q: {power: 1.0e-4, sample_time: 0.1}
  dq: {power: 1.0e-7, sample_time: 0.1}
figures: [tcp_pose, observer]
report:
  figure: "3.18"
  claim: "With noise injected on q and dq (same conditions as Task 10) the observer's estimate becomes noisy."
  stated: {noise_power_q: 1.0e-4, noise_power_dq: 1.0e-7, sample_time: 0.1, seed: 23341}
