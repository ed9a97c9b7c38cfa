# The UR5 (URDF, 6 joints) held at rest by gravity_compensation, tau = g(q).
title: UR5, gravity compensation at rest
robot:
  urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
  tip: tool0
  name: ur5
duration: 2.0
dt: 0.001
q0: [0.2, -1.2, 1.4, -1.0, -1.5, 0.3]
controller:
  type: gravity_compensation
figures: [joints, torques]
