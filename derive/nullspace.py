"""Pseudo-inverse and nullspace projectors of the translational task.

The 2 x 2 Gram matrices are inverted in closed form with a damping lam:
(A + lam^2 I)^-1. For J J^T the determinant is written as
sum of squared minors + lam^2 tr(J J^T) + lam^4, a sum of non-negative terms,
so it stays positive in floating point at every configuration when lam > 0.
For lam = 0 these are the exact expressions of Problems 2.5.1 and 2.5.2.
"""

from __future__ import annotations

import sympy as sp

from .manipulability import manipulability_squared
from .simplify import symbolic_solve


def _inverse_2x2(a: sp.Matrix, det: sp.Expr) -> sp.Matrix:
    return sp.Matrix([[a[1, 1], -a[0, 1]], [-a[1, 0], a[0, 0]]]) / det


def pseudo_inverse(jt: sp.Matrix, lam: sp.Symbol) -> sp.Matrix:
    """J+ = J^T (J J^T + lam^2 I)^-1, n x 2 (damped least squares for lam > 0)."""
    gram = (jt * jt.T).applyfunc(sp.expand)
    damped = gram + lam**2 * sp.eye(2)
    det = manipulability_squared(jt) + lam**2 * gram.trace() + lam**4
    return jt.T * _inverse_2x2(damped, det)


def projector_static(jt: sp.Matrix, j_pinv: sp.Matrix) -> sp.Matrix:
    """I - J^T J+^T (Problem 2.5.7); symmetric, equals I - J+ J."""
    return sp.eye(jt.cols) - jt.T * j_pinv.T


def task_space_inertia(jt: sp.Matrix, m: sp.Matrix, lam: sp.Symbol) -> tuple[sp.Matrix, sp.Matrix]:
    """(M^-1 J^T, Lambda) with Lambda = (J M^-1 J^T + lam^2 I)^-1, the task-space inertia for lam = 0."""
    minv_jt = symbolic_solve(m, jt.T, symmetric=True)  # M^-1 J^T, n x 2
    lam_inv = jt * minv_jt + lam**2 * sp.eye(2)  # J M^-1 J^T + lam^2 I
    det = lam_inv[0, 0] * lam_inv[1, 1] - lam_inv[0, 1] * lam_inv[1, 0]
    return minv_jt, _inverse_2x2(lam_inv, det)


def projector_dynamic(jt: sp.Matrix, m: sp.Matrix, lam: sp.Symbol) -> sp.Matrix:
    """N = I - J^T (J M^-1 J^T + lam^2 I)^-1 J M^-1 (Problem 2.5.1).

    J M^-1 N = 0 for lam = 0: a torque N tau causes no TCP acceleration.
    """
    minv_jt, task_inertia = task_space_inertia(jt, m, lam)
    return sp.eye(jt.cols) - jt.T * task_inertia * minv_jt.T
