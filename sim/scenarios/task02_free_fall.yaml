# Task 2: the arm falls from q0 with no input torque. The plant's joint
# friction is the robot file's 1.0 N m s/rad (SPEC: the report gives none);
# 60 s lets the swing die out (still swinging at 5 s, settled by ~30 s).
task: 2
title: Free fall, no input torque
robot: ../../robots/planar3.yaml
duration: 60.0
dt: 0.001
q0_deg: [-60, -30, 20]
figures: [joints]
report:
  figure: "3.1"
  claim: "With no torque the arm settles into q_steady = [-90, 0, 0] deg."
  stated: {q_steady_deg: [-90, 0, 0]}
