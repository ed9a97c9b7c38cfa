# Task 12: Task 11's noisy wall contact for the observer gain K_I = 0.2 I.
# 30 s: the slowest gain (0.05, time constant 20 s) needs > 14 s to reach half
# of the contact torque.
# Unstated in the report, chosen here: the Cartesian gains are Task 9's
# critically damped set (K = 40 I, D = 50 I; Task 9 starts from the same q0).
# Wall contact: one-sided spring-damper on the penetration depth,
# k = 5e4 N/m, c = 300 N s/m (about 0.7 of critical damping for ~1 kg at the
# TCP; omega dt ~ 0.2 at dt = 1 ms, well inside RK4's stability region).
task: 12
title: Observer gain K_I = 0.2 I under noise
robot: ../../robots/planar3.yaml
duration: 30.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.5, 0.5]
  K: 40
  D: 50
observer: {K_I: 0.2}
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
  figure: "3.21"
  claim: "K_I = 0.2 I: balanced: some noise filtering, still responsive."
  stated: {K_I: 0.2, behaviour: balanced}
