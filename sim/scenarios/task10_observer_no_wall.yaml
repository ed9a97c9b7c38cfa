# Task 10 without the wall: the estimate must stay small.
# Unstated in the report, chosen here: the Cartesian gains are Task 9's
# critically damped set (K = 40 I, D = 50 I; Task 9 starts from the same q0).
# Wall contact: one-sided spring-damper on the penetration depth,
# k = 5e4 N/m, c = 300 N s/m (about 0.7 of critical damping for ~1 kg at the
# TCP; omega dt ~ 0.2 at dt = 1 ms, well inside RK4's stability region).
task: 10
title: External torque observer, no wall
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
figures: [tcp_pose, tcp_path, observer]
report:
  figure: "3.17"
  claim: "Without the wall x converges to x_d = -0.5 and the estimated external torques are an order of magnitude smaller than with the wall."
  stated: {x_steady: -0.5, ratio_to_wall_run: 0.1}
