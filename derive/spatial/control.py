"""The report's concepts on a spatial (and possibly redundant) chain, written into the model's Program.

The task is the tool's pose: position and orientation, 6 rows [v; omega] as the
base-frame Jacobian. Orientation error (a choice, stated in every doc string that
uses it): e_o = 1/2 vee(R R_d^T - R_d R^T), i.e. sin(theta) u for the rotation
(theta, u) that takes R_d to R; it is the proportional term of the classic
"sum of cross products" law, exact to first order, and vanishes at theta = 0 (and,
like every rotation-matrix error, at theta = pi, where it gives no torque).

- manipulability sqrt(det(J J^T)) of the 6 x n Jacobian and of its translational
  3 x n rows, by Cauchy-Binet (linalg.gram_determinant): exact and finite at
  singularities; its gradient d/dq sqrt(m^2 + eps^2) by reverse mode (Program.gradient);
- the damped pseudo-inverse J^T (J J^T + lam^2 I)^-1, the static projector
  I - J^+ J and the dynamically consistent one I - J^T Lambda J M^-1 with
  Lambda = (J M^-1 J^T + lam^2 I)^-1;
- the control laws: joint PD + g, Cartesian impedance on the pose, nullspace
  damping, singularity avoidance, their sum (the report's 2.5.7), the
  operational-space law, and the momentum observer (sigma, tau_hat).
"""

from __future__ import annotations

import sympy as sp

from . import linalg
from .model import TASK, SpatialGains, SpatialModel

ZERO = sp.Integer(0)


def _vee_skew_part(a: sp.Matrix) -> list[sp.Expr]:
    """vee(1/2 (A - A^T))."""
    half = sp.Rational(1, 2)
    return [half * (a[2, 1] - a[1, 2]), half * (a[0, 2] - a[2, 0]), half * (a[1, 0] - a[0, 1])]


def derive_control(model: SpatialModel) -> SpatialGains:
    """Add every concept and law to model.expr (names of d's program)."""
    pr, e, n = model.program, model.expr, model.n
    k = SpatialGains.for_dof(n)
    q, dq = model.q, model.dq
    jac, mass, g, c_dq = e["jacobian"], e["mass_matrix"], e["gravity_torque"], e["coriolis_torque"]
    jt = jac[:3, :]

    # Manipulability and its gradient.
    m2 = linalg.gram_determinant(pr, jac)
    m2_t = linalg.gram_determinant(pr, jt)
    e["manipulability_squared"] = sp.Matrix([m2])
    e["manipulability"] = sp.Matrix([sp.sqrt(m2)])
    e["manipulability_translational"] = sp.Matrix([sp.sqrt(m2_t)])
    dm2 = pr.gradient(m2, q)  # reverse mode: one backward pass for all n joints
    root = pr.name(sp.sqrt(m2 + k.eps**2))
    half_inv_root = pr.name(1 / (2 * root))
    e["manipulability_gradient"] = sp.Matrix([pr.name(x * half_inv_root) for x in dm2])

    # Pseudo-inverse and projectors.
    gram = linalg.gram(pr, jac, k.lam**2)
    gram_ldl = linalg.LDL(pr, gram)
    jpinv_t = gram_ldl.solve(jac)  # (J J^T + lam^2 I)^-1 J = (J^+)^T
    e["pseudo_inverse"] = jpinv_t.T
    eye = sp.eye(n)
    static = sp.Matrix(
        n, n, lambda r, c: pr.name(sp.expand(eye[r, c] - sum((jpinv_t[t, r] * jac[t, c] for t in range(TASK)), ZERO)))
    )
    e["nullspace_projector_static"] = static
    mass_ldl = linalg.LDL(pr, mass)
    y = mass_ldl.solve(jac.T)  # M^-1 J^T, n x 6
    task_gram = sp.zeros(TASK, TASK)
    for r in range(TASK):
        for c in range(r, TASK):
            v = sum((jac[r, i] * y[i, c] for i in range(n)), ZERO) + (k.lam**2 if r == c else 0)
            task_gram[r, c] = task_gram[c, r] = pr.name(sp.expand(v))
    task_ldl = linalg.LDL(pr, task_gram)  # Lambda^-1 (damped)
    w = task_ldl.solve(y.T)  # Lambda J M^-1, 6 x n
    dynamic = sp.Matrix(
        n, n, lambda r, c: pr.name(sp.expand(eye[r, c] - sum((jac[t, r] * w[t, c] for t in range(TASK)), ZERO)))
    )
    e["nullspace_projector"] = dynamic

    def apply_dynamic(v):
        """N v = v - J^T (Lambda J M^-1 v), without forming N."""
        wv = [pr.name(sp.expand(sum((w[t, i] * v[i] for i in range(n)), ZERO))) for t in range(TASK)]
        return [pr.name(sp.expand(v[r] - sum((jac[t, r] * wv[t] for t in range(TASK)), ZERO))) for r in range(n)]

    def apply_static(v):
        jv = [pr.name(sp.expand(sum((jac[t, i] * v[i] for i in range(n)), ZERO))) for t in range(TASK)]
        return [pr.name(sp.expand(v[r] - sum((jpinv_t[t, r] * jv[t] for t in range(TASK)), ZERO))) for r in range(n)]

    # Task error and twist.
    pos, rot = e["position"], e["rotation"]
    r_rdt = sp.Matrix(3, 3, lambda i, j: sum((rot[i, s] * k.r_d[j, s] for s in range(3)), ZERO))
    err = [pr.name(pos[i] - k.x_d[i]) for i in range(3)] + [pr.name(sp.expand(x)) for x in _vee_skew_part(r_rdt)]
    twist = [pr.name(sp.expand(sum((jac[r, c] * dq[c] for c in range(n)), ZERO))) for r in range(TASK)]
    e["pose_error"] = sp.Matrix(err)
    force = [
        pr.name(sp.expand(-sum((k.k_t[r, c] * err[c] + k.d_t[r, c] * twist[c] for c in range(TASK)), ZERO)))
        for r in range(TASK)
    ]

    def jt_times(f):
        return [pr.name(sp.expand(sum((jac[t, r] * f[t] for t in range(TASK)), ZERO))) for r in range(n)]

    damp = [pr.name(sp.expand(-sum((k.d_null[r, c] * dq[c] for c in range(n)), ZERO))) for r in range(n)]
    e["gravity_compensation"] = g
    e["joint_pd"] = sp.Matrix(
        [
            pr.name(sp.expand(-sum((k.k_p[r, c] * (q[c] - k.q_d[c]) + k.k_d[r, c] * dq[c] for c in range(n)), ZERO)))
            + g[r]
            for r in range(n)
        ]
    )
    impedance = [pr.name(x + g[r]) for r, x in enumerate(jt_times(force))]
    e["cartesian_impedance"] = sp.Matrix(impedance)
    null_damp = apply_dynamic(damp)
    e["nullspace_damping"] = sp.Matrix(null_damp)
    e["nullspace_damping_static"] = sp.Matrix(apply_static(damp))
    e["joint_pd_nullspace_damping"] = sp.Matrix([pr.name(a + b) for a, b in zip(e["joint_pd"], null_damp)])

    # Singularity avoidance: tau = -dU/dq, U = k_s / (2 (m^2 + eps)) while m < m_threshold.
    coef = pr.name(k.k_s / (2 * (m2 + k.eps) ** 2))
    avoid = [pr.name(coef * x) for x in dm2]
    active = m2 < k.m_threshold**2
    e["singularity_avoidance"] = sp.Matrix([sp.Piecewise((x, active), (0, True)) for x in avoid])
    projected_avoid = apply_dynamic(avoid)
    e["complete_control"] = sp.Matrix(
        [pr.name(impedance[r] + null_damp[r]) + sp.Piecewise((projected_avoid[r], active), (0, True)) for r in range(n)]
    )

    # Operational space: tau = J^T Lambda (a* - Jdot dq + J M^-1 (C dq + b dq)) + g - N D_null dq.
    u = mass_ldl.solve(sp.Matrix([c_dq[i] + k.b[i] * dq[i] for i in range(n)]))
    jdot_dq = e["jacobian_dot_times_dq"]
    accel = [
        pr.name(sp.expand(force[r] - jdot_dq[r] + sum((jac[r, i] * u[i, 0] for i in range(n)), ZERO)))
        for r in range(TASK)
    ]
    f_task = task_ldl.solve(sp.Matrix(accel))
    e["operational_space_control"] = sp.Matrix(
        [pr.name(x + g[r] + null_damp[r]) for r, x in enumerate(jt_times(list(f_task)))]
    )

    # Momentum observer. C^T dq = dT/dq with T = 1/2 dq^T M dq (Christoffel C: the terms of C^T dq
    # that are not dT/dq cancel in pairs), by reverse mode through p = M dq: one backward pass over
    # CRBA, without C dq's RNEA or a forward pass along dq over all of M.
    m_dq = e["momentum"]
    kinetic = pr.name(sp.expand(sum((dq[i] * m_dq[i] for i in range(n)), ZERO) / 2))
    ct_dq = pr.gradient(kinetic, q)
    e["coriolis_transpose_dq"] = sp.Matrix(ct_dq)
    sigma_next = [
        pr.name(sp.expand(k.sigma[i] + k.dt * (model.tau[i] + ct_dq[i] - g[i] + k.tau_hat[i]))) for i in range(n)
    ]
    e["observer_step_sigma"] = sp.Matrix(sigma_next)
    e["observer_step_tau_hat"] = sp.Matrix(
        [pr.name(sp.expand(sum((k.k_i[r, c] * (m_dq[c] - sigma_next[c]) for c in range(n)), ZERO))) for r in range(n)]
    )
    return k
