"""Real literals shared by every printer: the shortest decimal that rounds
back to the same double (repr), so printed constants are exact to the last bit."""

from __future__ import annotations

import math

import sympy as sp


def real_literal(value) -> str:
    x = float(sp.Rational(value)) if isinstance(value, (int, sp.Rational)) else float(value)
    if not math.isfinite(x):
        raise ValueError(f"non-finite constant {value} in a generated expression")
    text = repr(x)
    if "." not in text and "e" not in text:
        text += ".0"
    return text
