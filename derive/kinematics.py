"""Forward kinematics of a planar serial arm: TCP pose, Jacobians, J dot.

Link i's absolute angle is q1 + ... + qi, counter-clockwise from +x. The TCP
is the tip of the last link; its pose is [x, y, phi] with phi the last
absolute angle. Jacobians are obtained by differentiating the pose, never
typed in.
"""

from __future__ import annotations

import sympy as sp

from .simplify import planar_trigsimp_matrix
from .symbols import RobotSymbols


def absolute_angles(q: sp.Matrix) -> list[sp.Expr]:
    """theta_i = q1 + ... + qi."""
    return [sum(q[: i + 1], sp.Integer(0)) for i in range(q.rows)]


def _direction(angle: sp.Expr) -> sp.Matrix:
    return sp.Matrix([sp.cos(angle), sp.sin(angle)])


def joint_positions(q: sp.Matrix, p: RobotSymbols) -> list[sp.Matrix]:
    """Positions of joint 1..n and of the TCP (n + 1 points, base first)."""
    theta = absolute_angles(q)
    points = [sp.zeros(2, 1)]
    for i in range(p.n):
        points.append(points[-1] + p.length[i] * _direction(theta[i]))
    return points


def com_position(q: sp.Matrix, p: RobotSymbols, i: int) -> sp.Matrix:
    """Centre of mass of link i (0-based): com_i along the link from joint i."""
    theta = absolute_angles(q)
    base = joint_positions(q, p)[i]
    return base + p.com[i] * _direction(theta[i])


def tcp_pose(q: sp.Matrix, p: RobotSymbols) -> sp.Matrix:
    """[x, y, phi] of the TCP."""
    tip = joint_positions(q, p)[-1]
    return sp.Matrix([tip[0], tip[1], absolute_angles(q)[-1]])


def jacobian(pose: sp.Matrix, q: sp.Matrix) -> sp.Matrix:
    """d pose / d q (rows x, y, phi); 3 x n."""
    return planar_trigsimp_matrix(pose.jacobian(q))


def translational(j: sp.Matrix) -> sp.Matrix:
    """The 2 x n translational part (rows x, y) of a 3 x n pose Jacobian."""
    return j[:2, :]


def time_derivative(expr: sp.Matrix, q: sp.Matrix, dq: sp.Matrix) -> sp.Matrix:
    """d/dt of expr(q) along q' = dq, by the chain rule."""
    out = sp.zeros(*expr.shape)
    for qi, dqi in zip(q, dq):
        out += expr.diff(qi) * dqi
    return out


def jacobian_dot(j: sp.Matrix, q: sp.Matrix, dq: sp.Matrix) -> sp.Matrix:
    """J dot = sum_i dJ/dq_i dq_i; 3 x n."""
    return time_derivative(j, q, dq).applyfunc(sp.expand)
