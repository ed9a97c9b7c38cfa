"""Linear algebra written into a Program (derive/spatial/program.py): every entry one name.

Dense factorisations of small symmetric positive definite matrices (M, the damped
Gram matrices of the Jacobian) by an unrolled LDL^T, and the determinant of a
Gram matrix J J^T by Cauchy-Binet over the minors of J, which has no division:
exact and finite at singular configurations, where LDL^T's pivots vanish.
"""

from __future__ import annotations

from itertools import combinations

import sympy as sp

from .program import Program

ZERO = sp.Integer(0)


def product(pr: Program, a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """a b, each entry named."""
    return sp.Matrix(
        a.rows,
        b.cols,
        lambda r, c: pr.name(sp.expand(sum((a[r, k] * b[k, c] for k in range(a.cols)), ZERO))),
    )


def gram(pr: Program, a: sp.Matrix, damping=ZERO) -> sp.Matrix:
    """a a^T + damping I, symmetric: each pair computed once."""
    n = a.rows
    out = sp.zeros(n, n)
    for r in range(n):
        for c in range(r, n):
            v = sum((a[r, k] * a[c, k] for k in range(a.cols)), ZERO) + (damping if r == c else 0)
            out[r, c] = out[c, r] = pr.name(sp.expand(v))
    return out


class LDL:
    """A = L D L^T of a symmetric positive definite A (L unit lower triangular)."""

    def __init__(self, pr: Program, a: sp.Matrix):
        n = a.rows
        self.pr, self.n = pr, n
        lo = [[ZERO] * n for _ in range(n)]
        d = [ZERO] * n
        inv_d = [ZERO] * n
        for j in range(n):
            d[j] = pr.name(sp.expand(a[j, j] - sum((lo[j][k] ** 2 * d[k] for k in range(j)), ZERO)))
            inv_d[j] = pr.name(1 / d[j])
            for i in range(j + 1, n):
                v = (a[i, j] - sum((lo[i][k] * lo[j][k] * d[k] for k in range(j)), ZERO)) * inv_d[j]
                lo[i][j] = pr.name(sp.expand(v))
        self.lo, self.d, self.inv_d = lo, d, inv_d

    def solve(self, b: sp.Matrix) -> sp.Matrix:
        """A^-1 b, column by column."""
        pr, n, lo = self.pr, self.n, self.lo
        out = sp.zeros(n, b.cols)
        for c in range(b.cols):
            y = [ZERO] * n
            for i in range(n):
                y[i] = pr.name(sp.expand(b[i, c] - sum((lo[i][k] * y[k] for k in range(i)), ZERO)))
            x = [ZERO] * n
            for i in reversed(range(n)):
                x[i] = pr.name(sp.expand(y[i] * self.inv_d[i] - sum((lo[k][i] * x[k] for k in range(i + 1, n)), ZERO)))
            for i in range(n):
                out[i, c] = x[i]
        return out


def gram_determinant(pr: Program, a: sp.Matrix) -> sp.Expr:
    """det(a a^T) = sum over the a.rows-column subsets S of det(a[:, S])^2 (Cauchy-Binet).

    The minors are built row by row, each k x k minor from k of the (k-1) x (k-1)
    minors above it (Laplace expansion along row k), so all of them share work.
    Zero for rank-deficient a, never a division.
    """
    rows, cols = a.rows, a.cols
    if rows > cols:
        return ZERO
    minors: dict[tuple[int, ...], sp.Expr] = {(c,): a[0, c] for c in range(cols)}
    for k in range(1, rows):
        nxt: dict[tuple[int, ...], sp.Expr] = {}
        for subset in combinations(range(cols), k + 1):
            terms = ZERO
            for pos, c in enumerate(subset):
                rest = subset[:pos] + subset[pos + 1 :]
                sign = 1 if (k + pos) % 2 == 0 else -1
                terms += sign * a[k, c] * minors[rest]
            nxt[subset] = pr.name(sp.expand(terms))
        minors = nxt
    return pr.name(sp.expand(sum((m**2 for m in minors.values()), ZERO)))
