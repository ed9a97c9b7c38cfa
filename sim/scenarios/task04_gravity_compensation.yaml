# Task 4: tau = g(q) only; the arm must stay where it starts.
task: 4
title: Gravity compensation holds the start configuration
robot: ../../robots/planar3.yaml
duration: 10.0
dt: 0.001
q0_deg: [90, -45, 35]
controller: {type: gravity_compensation}
figures: [joints, torques]
report:
  figure: "3.4"
  claim: "With gravity compensation q_steady equals q0 = [90, -45, 35] deg."
  stated: {q_steady_deg: [90, -45, 35]}
