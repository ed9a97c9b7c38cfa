"""Control laws of the report, as expressions over state, targets and gains.

Gains are full symbolic matrices (inputs, not constants): the square-root
damping design gives a full K_d, and users tune off-diagonal terms.
operational_space_control is an extension beyond the report: the law that
keeps the TCP decoupled from the nullspace (erratum 12).
Each law that the report writes without gravity compensation but simulates
with it (2.3.4, 2.5.7) adds g(q) explicitly, so the function does what its
task needs; see docs/errata.md.
"""

from __future__ import annotations

import sympy as sp

from .nullspace import task_space_inertia


def gravity_compensation(g: sp.Matrix) -> sp.Matrix:
    """tau = g(q) (Task 4)."""
    return g


def joint_pd(q, dq, q_d, k_p, k_d, g) -> sp.Matrix:
    """tau = -K_p (q - q_d) - K_d dq + g(q) (Problem 2.2.1)."""
    return -k_p * (q - q_d) - k_d * dq + g


def cartesian_force(x, dx, x_d, k_t, d_t) -> sp.Matrix:
    """F = F_K + F_D = -K_t (x - x_d) - D_t dx (Problems 2.3.2, 2.3.3, regulation)."""
    return -k_t * (x - x_d) - d_t * dx


def cartesian_impedance(jt, x, dx, x_d, k_t, d_t, g) -> sp.Matrix:
    """tau = J^T (-K_t (x - x_d) - D_t dx) + g(q) (Problem 2.3.4 with gravity compensation)."""
    return jt.T * cartesian_force(x, dx, x_d, k_t, d_t) + g


def nullspace_damping(projector, d_null, dq) -> sp.Matrix:
    """tau_0 = -N D dq (Problem 2.5.3)."""
    return -projector * d_null * dq


def complete_control(tau_impedance, projector, d_null, dq, tau_avoid) -> sp.Matrix:
    """tau = tau_i + N (-D dq) + N tau_avoid (Problem 2.5.7, sign corrected: erratum 8)."""
    return tau_impedance + nullspace_damping(projector, d_null, dq) + projector * tau_avoid


def joint_pd_nullspace_damping(tau_pd, projector, d_null, dq) -> sp.Matrix:
    """tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq (Task 16 read in joint space).

    Task 16 gives 3 x 3 joint gains K_p, K_d and a joint target q_d: this is the
    joint PD of 2.2.1 with gravity compensation plus the nullspace damping of
    2.5.3, the reading under which the report's Figure 3.22 description holds
    (the Cartesian reading x_d = FK(q_d) is errata 12 and 13's).
    """
    return tau_pd + nullspace_damping(projector, d_null, dq)


def operational_space_control(jt, jt_dot_dq, m, c_dq, g, friction_dq, x, dx, x_d, k_t, d_t, lam, tau_null) -> sp.Matrix:
    """tau = Jt^T Lambda (F - Jt' dq + Jt M^-1 (C dq + B dq)) + g + tau_null (extension, not in the report).

    Lambda = (Jt M^-1 Jt^T + lam^2 I)^-1 is the task-space inertia and F the
    impedance force of 2.3.4. With the plant M q'' + C q' + g + B q' = tau,
    x'' = Jt q'' + Jt' q' gives x'' = F exactly for lam = 0, whatever tau_null
    does in the dynamically consistent nullspace (J M^-1 N = 0): the TCP is
    decoupled from the self-motion, which the report's 2.5.7 is not (erratum 12).
    """
    minv_jt, task_inertia = task_space_inertia(jt, m, lam)  # M^-1 Jt^T (n x 2), Lambda
    accel = cartesian_force(x, dx, x_d, k_t, d_t) - jt_dot_dq + minv_jt.T * (c_dq + friction_dq)
    return jt.T * (task_inertia * accel) + g + tau_null
