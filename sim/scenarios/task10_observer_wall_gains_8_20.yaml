# Task 10 (wall) with Task 9's "over-damped" gains, K = 8 I, D = 20 I, instead
# of the headline run's K = 40 I, D = 50 I (task10_observer_wall.yaml). The
# report does not state Task 10's gains; its contact time (t = 2.47047 s,
# Figure 3.16) is a property of them: with K = 40 I, D = 50 I the TCP reaches
# the wall at 1.28 s, with these at 2.63 s (2.53 s without joint friction),
# next to the report's; the verdict shows both (sim/verdicts/observer.py,
# ALTERNATIVE_GAINS_WALL_RUN), formatted from the runs.
# Everything else as in task10_observer_wall.yaml: start, target, wall, K_I.
task: 10
title: External torque observer, contact with the wall, K = 8 I, D = 20 I
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller:
  type: cartesian_impedance
  x_d: [-0.5, 0.5]
  K: 8
  D: 20
observer: {K_I: 10}
wall:
  point: [-0.2, 0.0]
  normal: [1.0, 0.0]
  stiffness: 50000.0
  damping: 300.0
figures: [tcp_pose, tcp_path, observer]
report:
  figure: "3.16"
  claim: "The TCP touches the wall at t = 2.47047 s in the report's run (gains not stated); x stays at the wall, x_steady = -0.2."
  stated: {x_steady: -0.2, contact_time: 2.47047}
