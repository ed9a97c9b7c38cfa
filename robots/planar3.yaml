# The report's 3-DOF planar arm (values recovered in shared/SPEC.md):
# three identical uniform rods of 1/3 m and 3 kg.
name: arm3
gravity: 9.81
links:
  - {length: "1/3", mass: 3, com: "1/6", inertia: "1/36", damping: 1.0}
  - {length: "1/3", mass: 3, com: "1/6", inertia: "1/36", damping: 1.0}
  - {length: "1/3", mass: 3, com: "1/6", inertia: "1/36", damping: 1.0}
