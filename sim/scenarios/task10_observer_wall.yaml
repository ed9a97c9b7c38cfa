# Task 10: momentum observer, K_I = 10 I, while the TCP is pushed into a wall.
# Unstated in the report, chosen here: the Cartesian gains are Task 9's
# critically damped set (K = 40 I, D = 50 I; Task 9 starts from the same q0).
# Wall contact: one-sided spring-damper on the penetration depth,
# k = 5e4 N/m, c = 300 N s/m (about 0.7 of critical damping for ~1 kg at the
# TCP; omega dt ~ 0.2 at dt = 1 ms, well inside RK4's stability region).
task: 10
title: External torque observer, contact with the wall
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
figures: [tcp_pose, tcp_path, observer]
report:
  figure: "3.16"
  claim: "x cannot reach x_d = -0.5 and stays at the wall, x_steady = -0.2; the observer spikes at contact (t = 2.47047 s in the report's run) and then settles."
  stated: {x_steady: -0.2, contact_time: 2.47047}
