# The Panda (URDF, 7 joints) held at rest by gravity_compensation, tau = g(q).
title: Panda, gravity compensation at rest
robot:
  urdf: example-robot-data:panda_description/urdf/panda.urdf
  tip: panda_hand
  lock: [panda_finger_joint1, panda_finger_joint2]
  name: panda
duration: 2.0
dt: 0.001
q0: [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
controller:
  type: gravity_compensation
figures: [joints, torques, tcp_pose]
