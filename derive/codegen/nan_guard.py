"""Keep NaN visible through every branch of a Piecewise.

The contract (docs/c_api.md): an input reaches an output when it is a free
symbol of the output's expression, in any branch or condition of a
Piecewise, and a NaN in an input is NaN in every output it reaches. A NaN
makes every comparison false, so the selected branch alone can hide it:
Piecewise((k_s f(q), m^2 < m_t^2), (0, True)) picks 0 for a NaN k_s (the
active branch is not evaluated) or a NaN m_t. Each branch that does not read
all the symbols of the Piecewise gets ``zero_unless_nan`` of the missing
ones added: 0 * x1 * x2 ..., which is +-0 for finite values (so finite
inputs give the same outputs, up to the sign of a zero) and NaN when any of
them is NaN or infinite. The product starts at 0 and never overflows.

A symbol of a branch's own comparison (< <= > >= ==) need not be added to
that branch: the branch is selected only when the comparison holds, which a
NaN operand prevents. The default branch reuses the last condition's
difference lhs - rhs as one factor (the guard this replaces, so its outputs
are unchanged wherever that difference overflows).
"""

from __future__ import annotations

import sympy as sp
from sympy.core.relational import Relational

from .dag import rebuild, symbols_in

# Comparisons that are false when an operand is NaN (Ne is true for NaN).
_NAN_FALSE = ("<", "<=", ">", ">=", "==")


class zero_unless_nan(sp.Function):
    """0 * x1 * x2 * ..., kept unevaluated so SymPy does not fold it to 0;
    printed left to right with the 0 first (each product stays +-0 or NaN)."""

    is_real = True


def _reads(cond) -> set:
    """The symbols whose NaN a true condition rules out."""
    if isinstance(cond, Relational) and cond.rel_op in _NAN_FALSE:
        return symbols_in([cond])
    return set()


def _guard_pieces(node: sp.Piecewise) -> sp.Piecewise:
    pieces = list(node.args)
    everything = symbols_in([part for piece in pieces for part in piece])
    relations = [cond for _, cond in pieces if isinstance(cond, Relational)]
    guarded = []
    for value, cond in pieces:
        missing = everything - symbols_in([value]) - _reads(cond)
        if not missing:
            guarded.append((value, cond))
            continue
        factors = []
        if cond == sp.true and relations:
            difference = relations[-1].lhs - relations[-1].rhs
            if missing & symbols_in([difference]):
                factors.append(difference)
                missing -= symbols_in([difference])
        factors.extend(sorted(missing, key=lambda s: s.name))
        guarded.append((value + zero_unless_nan(*factors), cond))
    if all(new is old for new, old in zip((v for v, _ in guarded), (v for v, _ in pieces))):
        return node
    return sp.Piecewise(*guarded)


def guard_piecewise(expr: sp.Expr, cache: dict | None = None) -> sp.Expr:
    """Every Piecewise in expr with each branch reading all of its symbols."""
    return rebuild(expr, lambda node: _guard_pieces(node) if isinstance(node, sp.Piecewise) else node, cache)


def extra_guard_ops(expr) -> int:
    """Operations count_ops misses in expr: it counts zero_unless_nan(x1..xk)
    as one, the printed 0*x1*...*xk takes k multiplications."""
    return sum(len(node.args) - 1 for node in sp.preorder_traversal(expr) if isinstance(node, zero_unless_nan))
