"""Settling tolerances shared by several task families (all ours: the report
states settled values, never how close a run must come to them)."""

from __future__ import annotations

FINAL_ANGLE_TOL_DEG = 0.1  # Tasks 2/3/16: a settled angle agrees with its stated/desired value within this
FINAL_POSITION_TOL_M = 1e-3  # Tasks 3/8/10/17: a settled TCP coordinate agrees within this (1 mm)
