"""Identification of a robot's dynamic parameters from logs (python -m ident; docs/identification.md).

log.py (read and check a log), signals.py (scipy.signal filtering and differentiation), fit.py (the
torque and momentum paths, least squares, standard errors), physical.py (a consistent robot file),
plots.py (the validation figure), excitation.py (excitation design), tracking.py (a plant's run).
"""
