# The UR5 (6 joints, not redundant) to a nearby tool pose under cartesian_impedance
# (x_d, R_d = FK(q_d)).
title: UR5, Cartesian impedance to a nearby pose
robot:
  urdf: example-robot-data:ur_description/urdf/ur5_robot.urdf
  tip: tool0
  name: ur5
duration: 5.0
dt: 0.001
q0: [0.2, -1.2, 1.4, -1.0, -1.5, 0.3]
controller:
  type: cartesian_impedance
  q_d: [0.3, -1.1, 1.3, -0.9, -1.4, 0.2]
  K: [300, 300, 300, 30, 30, 30]
  D: [40, 40, 40, 4, 4, 4]
figures: [joints, torques, tcp_pose, tcp_path]
