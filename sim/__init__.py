"""Simulator of the report's tasks on the generated code.

scenario.py   scenario files: schema and one-line validation errors
gains.py      design-time gains and targets (square-root damping, x_d = FK(q_d))
noise.py      band-limited white noise (Simulink semantics), seeded
native.py     the C inner loop (csrc/) through cffi
run.py        one scenario -> one C call -> a Trajectory
trajectory.py arrays of a run and their CSV form
analysis.py   key numbers of a run (step response, contact, observer, nullspace)
verdicts/     per task: our numbers, the report's, and a verdict (one module per task family)
plots.py      figures; report.py the whole report
(the MuJoCo oracle of the tests is tests/mujoco_oracle.py)
"""
