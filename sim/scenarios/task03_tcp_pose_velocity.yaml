# Task 3: forward kinematics and TCP velocity J(q) dq of the Task 2 run.
task: 3
title: TCP pose and velocity during the free fall
robot: ../../robots/planar3.yaml
duration: 60.0
dt: 0.001
q0_deg: [-60, -30, 20]
figures: [tcp_pose, tcp_velocity]
report:
  figure: "3.2, 3.3"
  claim: "The TCP settles at x_steady = [0, -1, -90 deg] and its velocity goes to zero."
  stated: {x_steady: [0.0, -1.0], phi_steady_deg: -90, dx_steady: [0.0, 0.0, 0.0]}
