"""Manipulability of the translational task and the singularity-avoidance law.

Two measures, kept apart because the report mixes them (docs/errata.md erratum 4):
- exact: m(q) = sqrt(det(J J^T)) for the 2 x n translational Jacobian, with
  det(J J^T) written as the Cauchy-Binet sum of squared 2 x 2 minors, which is
  non-negative in floating point too;
- report: m_kin(q) = l1 l2 |sin q2|, the two-link closed form of Problem 2.5.5.

The avoidance torque is tau = -dU/dq of U = 1/2 k_s / (m^2 + eps), active
while m < m_threshold. For eps = 0 this is the report's U = 1/2 k_s p^2 with
p = 1/m. Regularising m^2 (>= 0 for every q) rather than sin^3 q2 keeps the
torque finite for both signs of sin q2 (docs/errata.md erratum 5).
"""

from __future__ import annotations

from itertools import combinations

import sympy as sp

from .simplify import planar_trigsimp
from .symbols import RobotSymbols


def jacobian_minors(jt: sp.Matrix) -> dict[tuple[int, int], sp.Expr]:
    """2 x 2 minors det(J[:, (j, k)]) of the translational Jacobian, j < k."""
    return {
        (j, k): planar_trigsimp(jt[0, j] * jt[1, k] - jt[0, k] * jt[1, j]) for j, k in combinations(range(jt.cols), 2)
    }


def manipulability_squared(jt: sp.Matrix) -> sp.Expr:
    """det(J J^T) by Cauchy-Binet: the sum of squared 2 x 2 minors."""
    return sp.Add(*[minor**2 for minor in jacobian_minors(jt).values()])


def manipulability(jt: sp.Matrix) -> sp.Expr:
    """Exact m(q) = sqrt(det(J J^T))."""
    return sp.sqrt(manipulability_squared(jt))


def manipulability_report_squared(q: sp.Matrix, p: RobotSymbols) -> sp.Expr:
    """m_kin^2 = l1^2 l2^2 sin^2 q2 (Problem 2.5.5)."""
    return p.length[0] ** 2 * p.length[1] ** 2 * sp.sin(q[1]) ** 2


def manipulability_report(q: sp.Matrix, p: RobotSymbols) -> sp.Expr:
    """m_kin = l1 l2 |sin q2|, the two-link measure the report uses."""
    return p.length[0] * p.length[1] * sp.Abs(sp.sin(q[1]))


def regularised_gradient(m_squared: sp.Expr, q: sp.Matrix, eps: sp.Symbol) -> sp.Matrix:
    """d/dq sqrt(m^2 + eps^2): equals dm/dq for eps = 0 away from m = 0, finite for eps > 0."""
    smooth = sp.sqrt(m_squared + eps**2)
    return sp.Matrix([smooth.diff(qi) for qi in q])


def avoidance_potential(m_squared: sp.Expr, k_s: sp.Symbol, m_threshold: sp.Symbol, eps: sp.Symbol) -> sp.Expr:
    """U = 1/2 k_s / (m^2 + eps) where m < m_threshold, else 0."""
    return sp.Piecewise((sp.Rational(1, 2) * k_s / (m_squared + eps), m_squared < m_threshold**2), (0, True))


def avoidance_torque(potential: sp.Expr, q: sp.Matrix) -> sp.Matrix:
    """tau = -dU/dq, derived from the potential."""
    return sp.Matrix([-potential.diff(qi) for qi in q])
