# The Panda (7 joints, one redundant) holding its start pose (x_d, R_d = FK(q0))
# under operational_space_control with nullspace damping D_null = 5 I, starting
# with a self-motion: dq0 = 0.5 v, v the right singular vector of J(q0) (6 x 7,
# the generated jacobian) with the zero singular value, so J(q0) dq0 = 0 (7e-17).
# The law decouples the tool from the nullspace: the pose stays while the
# self-motion is damped out.
title: Panda, operational-space law, self-motion damped by D_null = 5 I
robot:
  urdf: example-robot-data:panda_description/urdf/panda.urdf
  tip: panda_hand
  lock: [panda_finger_joint1, panda_finger_joint2]
  name: panda
duration: 3.0
dt: 0.001
q0: [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
dq0: [0.37471203469012077, 0.03563796237754252, -0.2633130984759835, -0.0037363830335688138,
      -0.14320329277347743, 0.016516190468171023, 0.1348818397710485]
controller:
  type: operational_space_control
  q_d: [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
  K: [300, 300, 300, 30, 30, 30]
  D: [40, 40, 40, 4, 4, 4]
  D_null: 5
  lam: 0.0
figures: [joints, tcp_velocity, tcp_pose]
