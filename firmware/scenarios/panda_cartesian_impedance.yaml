# The firmware's recorded closed loop for a spatial arm: the Panda (URDF,
# 7 joints, fingers locked) under cartesian_impedance to a nearby tool pose,
# tau = J^T (-K e - D J dq) + g(q) with e = [p - x_d; e_o] on [position;
# orientation], with the momentum observer (K_I = 10 I), so the float build
# runs the model terms, the pose law and the observer on seven joints. The
# target is x_d, R_d = FK(q_d) (sim/scenarios/spatial/panda_cartesian_impedance.yaml's),
# 37 mm and about 0.2 rad from the start pose; the plant's joint friction
# (the simulator's default damping) is the torque the observer sees.
# 2 s at 1 ms, rows every 10 ms: 201 controller steps (observer step 10 ms).
# Generate the Panda with the functions this run and the firmware need
# (firmware/README.md, "Spatial arms"), then python -m firmware --scenario this file.
title: Panda, Cartesian impedance with the momentum observer (firmware recording)
robot:
  urdf: example-robot-data:panda_description/urdf/panda.urdf
  tip: panda_hand
  lock: [panda_finger_joint1, panda_finger_joint2]
  name: panda
duration: 2.0
dt: 0.001
output_every: 0.01
q0: [0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7]
controller:
  type: cartesian_impedance
  q_d: [0.45, -0.4, 0.1, -1.85, 0.2, 1.5, 0.9]
  K: [300, 300, 300, 30, 30, 30]
  D: [40, 40, 40, 4, 4, 4]
observer: {K_I: 10}
