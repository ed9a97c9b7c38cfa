"""Trigonometric simplification tuned to planar serial arms.

Every expression of a planar arm is a polynomial in sin and cos of sums of
joint angles. Expanding, rewriting sin^2 as 1 - cos^2 (TR5) and folding
products back into sums and differences of angles (TR10i) reaches the compact
textbook form in milliseconds, where a general ``simplify`` takes minutes.
"""

from __future__ import annotations

import sympy as sp
from sympy.simplify.fu import TR5, TR10i


def planar_trigsimp(expr: sp.Expr) -> sp.Expr:
    """Compact form of a planar-arm expression (exact; equal to the input)."""
    return TR10i(sp.expand(TR5(sp.expand(expr))))


def planar_trigsimp_matrix(m: sp.Matrix) -> sp.Matrix:
    return m.applyfunc(planar_trigsimp)


def symbolic_solve(a: sp.Matrix, b: sp.Matrix, symmetric: bool = False) -> sp.Matrix:
    """x with a x = b, as a nested expression over the entries of a and b.

    Solving on placeholder symbols and substituting afterwards keeps the entries
    of ``a`` as shared subexpressions (found again by CSE) instead of expanding
    an n x n symbolic inverse. No pivoting: callers pass SPD matrices (M) or
    regularised Gram matrices.
    """
    n = a.rows
    entries: dict[tuple[int, int], sp.Dummy] = {}

    def placeholder(i: int, j: int) -> sp.Dummy:
        key = (min(i, j), max(i, j)) if symmetric else (i, j)
        return entries.setdefault(key, sp.Dummy(f"a{key[0]}{key[1]}"))

    place_a = sp.Matrix(n, n, placeholder)
    place_b = sp.Matrix(b.rows, b.cols, lambda i, j: sp.Dummy(f"b{i}{j}"))
    x = place_a.LUsolve(place_b)
    subs = {place_a[i, j]: a[i, j] for i in range(n) for j in range(n)}
    subs.update({place_b[i, j]: b[i, j] for i in range(b.rows) for j in range(b.cols)})
    return x.xreplace(subs)
