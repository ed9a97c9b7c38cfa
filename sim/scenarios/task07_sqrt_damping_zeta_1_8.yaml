# Task 7: K_d = 2 zeta M(q0) sqrt(M(q0)^-1 K_p) (Problem 2.2.3), designed once
# at q0 from the generated M(q0) by derive.gain_design.damping_sqrt_design.
task: 7
title: Square-root damping design, zeta = 1.8
robot: ../../robots/planar3.yaml
duration: 15.0
dt: 0.001
q0_deg: [90, -45, 60]
controller:
  type: joint_pd
  q_d_deg: [-75, 45, -60]
  K_p: 10
  K_d: {design: sqrt_damping, zeta: 1.8}
figures: [joints, torques]
report:
  figure: "3.10"
  claim: "zeta = 1.8: overdamped response; the printed K_d table."
  stated:
    zeta: 1.8
    response: overdamped
    K_d: [[16.71, 6.69, 1.91], [6.70, 6.87, 1.25], [1.90, 1.26, 3.03]]
