# The firmware's recorded closed loop: Task 10's wall run (sim/scenarios/
# task10_observer_wall.yaml: q0, x_d, K = 40 I, D = 50 I, the wall, K_I = 10 I)
# with the complete control law of Problem 2.5.7 as the controller, so every
# term the firmware evaluates is live: nullspace damping D_null = 5 I as in
# Task 16, singularity avoidance k_s = 0.01, m_threshold = 0.0732, eps = 1e-6
# and lam = 0.01 as in Task 17. The dynamically consistent nullspace torque
# does not move the TCP, so the contact with the wall is Task 10's.
# 4 s cover the approach, the contact (t ~ 2.5 s) and the settling; rows every
# 10 ms give 401 controller steps for the target (observer step 10 ms).
task: 10
title: Task 10 wall contact under the complete control law (firmware recording)
robot: ../../robots/planar3.yaml
duration: 4.0
dt: 0.001
output_every: 0.01
q0_deg: [90, -45, 35]
controller:
  type: complete_control
  x_d: [-0.5, 0.5]
  K: 40
  D: 50
  D_null: 5
  k_s: 0.01
  m_threshold: 0.0732
  eps: 1.0e-6
  lam: 0.01
observer: {K_I: 10}
wall:
  point: [-0.2, 0.0]
  normal: [1.0, 0.0]
  stiffness: 50000.0
  damping: 300.0
