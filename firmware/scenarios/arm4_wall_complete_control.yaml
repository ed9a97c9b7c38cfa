# The firmware's recorded closed loop for a robot other than the report's arm:
# the 4-link arm of robots/planar4.yaml (reach 1.1 m) under the complete
# control law, reaching for a TCP target beyond a wall, with the momentum
# observer, so every term the firmware evaluates is live on four joints:
# Cartesian impedance (K = 40 I, D = 30 I), nullspace damping D_null = 2 I,
# singularity avoidance (k_s = 0.01, m_threshold = 0.05), lam = 0.01.
# 2 s at 1 ms, rows every 10 ms: 201 controller steps (observer step 10 ms).
title: 4-link wall contact under the complete control law (firmware recording)
robot: ../../robots/planar4.yaml
duration: 2.0
dt: 0.001
output_every: 0.01
q0_deg: [60, -30, -30, 20]
controller:
  type: complete_control
  x_d: [-0.45, 0.6]
  K: 40
  D: 30
  D_null: 2
  k_s: 0.01
  m_threshold: 0.05
  eps: 1.0e-6
  lam: 0.01
observer: {K_I: 10}
wall:
  point: [-0.15, 0.0]
  normal: [1.0, 0.0]
  stiffness: 50000.0
  damping: 300.0
