# A 4-link arm with unequal links, masses and centres of mass: the toolchain's
# check that nothing is specific to the report's arm.
name: arm4
gravity: 9.81
links:
  - {length: 0.4, mass: 4.0, com: 0.15, inertia: 0.06, damping: 0.8}
  - {length: 0.3, mass: 2.5, com: 0.12, inertia: 0.02, damping: 0.6}
  - {length: 0.25, mass: 1.5, com: 0.1, inertia: 0.008, damping: 0.4}
  - {length: 0.15, mass: 0.5, com: 0.09, inertia: 0.001, damping: 0.2}
