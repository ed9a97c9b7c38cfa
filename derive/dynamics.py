"""Lagrangian rigid-body dynamics of a planar serial arm.

T = sum_i 1/2 m_i |v_ci|^2 + 1/2 I_i theta_i'^2, V = sum_i m_i g0 y_ci.
M(q) is the Hessian of T in q dot; C(q, q dot) comes from the Christoffel
symbols of M; g(q) = dV/dq. The joint friction of the plant is not part of
the rigid-body model (the simulator adds it).
"""

from __future__ import annotations

import sympy as sp

from .kinematics import absolute_angles, com_position
from .simplify import planar_trigsimp_matrix, symbolic_solve
from .symbols import RobotSymbols


def kinetic_energy(q: sp.Matrix, dq: sp.Matrix, p: RobotSymbols) -> sp.Expr:
    """T = sum_i 1/2 m_i v_ci^T v_ci + 1/2 I_i theta_i'^2 with v_ci = J_ci dq.

    The Gram matrix J_ci^T J_ci of each link is simplified entry by entry
    (small expressions) before the quadratic form is built: the same T, but
    simplifying the assembled T of a 5-link arm takes seconds.
    """
    theta_dot = absolute_angles(dq)
    t = sp.Integer(0)
    for i in range(p.n):
        j_com = com_position(q, p, i).jacobian(q)
        gram = planar_trigsimp_matrix(j_com.T * j_com)
        t += (
            sp.Rational(1, 2) * p.mass[i] * (dq.T * gram * dq)[0] + sp.Rational(1, 2) * p.inertia[i] * theta_dot[i] ** 2
        )
    return sp.expand(t)


def potential_energy(q: sp.Matrix, p: RobotSymbols) -> sp.Expr:
    """Gravity acts along -y."""
    return sp.expand(sum((p.mass[i] * p.gravity * com_position(q, p, i)[1] for i in range(p.n)), sp.Integer(0)))


def lagrangian(kinetic: sp.Expr, potential: sp.Expr) -> sp.Expr:
    """L = T - V."""
    return kinetic - potential


def mass_matrix(kinetic: sp.Expr, dq: sp.Matrix) -> sp.Matrix:
    """M(q) = d^2 T / d dq^2 (T is quadratic in dq)."""
    return planar_trigsimp_matrix(sp.hessian(kinetic, dq))


def christoffel(m: sp.Matrix, q: sp.Matrix) -> list[list[list[sp.Expr]]]:
    """c[i][j][k] = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k)."""
    n = q.rows
    dm = [m.diff(qi) for qi in q]
    return [
        [[sp.expand(sp.Rational(1, 2) * (dm[i][k, j] + dm[j][k, i] - dm[k][i, j])) for k in range(n)] for j in range(n)]
        for i in range(n)
    ]


def coriolis_matrix(m: sp.Matrix, q: sp.Matrix, dq: sp.Matrix) -> sp.Matrix:
    """C[k, j] = sum_i c_ijk dq_i, so that M dot - 2 C is skew-symmetric."""
    n = q.rows
    c = christoffel(m, q)
    return sp.Matrix(n, n, lambda k, j: sp.expand(sum((c[i][j][k] * dq[i] for i in range(n)), sp.Integer(0))))


def gravity_torque(potential: sp.Expr, q: sp.Matrix) -> sp.Matrix:
    """g(q) = dV/dq."""
    return sp.Matrix([sp.expand(potential.diff(qi)) for qi in q])


def momentum(m: sp.Matrix, dq: sp.Matrix) -> sp.Matrix:
    """Generalised momentum p = M(q) dq."""
    return (m * dq).applyfunc(sp.expand)


def forward_dynamics_rhs(c: sp.Matrix, g: sp.Matrix, dq: sp.Matrix, tau: sp.Matrix) -> sp.Matrix:
    """tau - C dq - g: the right-hand side of M q ddot = tau - C dq - g."""
    return (tau - c * dq - g).applyfunc(sp.expand)


def forward_dynamics(m: sp.Matrix, rhs: sp.Matrix) -> sp.Matrix:
    """q ddot = M^-1 (tau - C dq - g), as a solve over the entries of M."""
    return symbolic_solve(m, rhs, symmetric=True)
