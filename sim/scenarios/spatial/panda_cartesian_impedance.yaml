# The Panda (URDF, 7 joints) to a nearby tool pose under cartesian_impedance,
# tau = J^T (K e - D J dq) + g(q) with e = [x_d - x; -e_o] (pose_error), K and D
# 6 x 6 on [position; orientation]. The target is x_d, R_d = FK(q_d), 37 mm and
# about 0.2 rad from the start pose.
title: Panda, Cartesian impedance to a nearby pose
robot:
  urdf: example-robot-data:panda_description/urdf/panda.urdf
  tip: panda_hand
  lock: [panda_finger_joint1, panda_finger_joint2]
  name: panda
duration: 3.0
dt: 0.001
q0: [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
controller:
  type: cartesian_impedance
  q_d: [0.45, -0.4, 0.1, -1.85, 0.2, 1.5, 0.9]
  K: [300, 300, 300, 30, 30, 30]
  D: [40, 40, 40, 4, 4, 4]
figures: [joints, torques, tcp_pose, tcp_path]
