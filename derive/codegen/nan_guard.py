"""Keep NaN visible through the default branch of a Piecewise.

A NaN makes every comparison false, so Piecewise((e, a > b), (0, True)) would
silently select 0 for a NaN manipulability. The default branch becomes
0 * (a - b) instead (``zero_unless_nan``): 0 for finite a, b and NaN otherwise.
"""
from __future__ import annotations

import sympy as sp
from sympy.core.relational import Relational

from .dag import rebuild


class zero_unless_nan(sp.Function):
    """0 * x, kept unevaluated so SymPy does not fold it to 0."""
    nargs = 1
    is_real = True


def guard_piecewise(expr: sp.Expr, cache: dict | None = None) -> sp.Expr:
    def rewrite(node):
        if not isinstance(node, sp.Piecewise):
            return node
        *pieces, (default, last_cond) = node.args
        if last_cond != sp.true or not pieces or not isinstance(pieces[-1][1], Relational):
            return node
        rel = pieces[-1][1]
        return sp.Piecewise(*pieces, (default + zero_unless_nan(rel.lhs - rel.rhs), True))
    return rebuild(expr, rewrite, cache)
