"""Assemble the whole symbolic model of an n-link arm, stage by stage.

No file I/O: the input is the link count (or a Robot, for n), the output a
Model holding every expression in terms of state, parameter and gain symbols.
Numeric substitution from a robot file is the separate ``Model.numeric``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import sympy as sp

from . import control, dynamics, kinematics, manipulability, nullspace, observer, regressor
from .symbols import RobotSymbols, State, matrix, vector


@dataclass(frozen=True)
class Gains:
    """Targets and gains: inputs of the control laws, never constants."""

    q_d: sp.Matrix
    k_p: sp.Matrix
    k_d: sp.Matrix
    x_d: sp.Matrix
    k_t: sp.Matrix
    d_t: sp.Matrix
    d_null: sp.Matrix
    k_s: sp.Symbol
    m_threshold: sp.Symbol
    eps: sp.Symbol  # regularisation of m^2 in the avoidance potential and gradient
    lam: sp.Symbol  # damping of the pseudo-inverse / projector Gram matrices
    k_i: sp.Matrix
    dt: sp.Symbol
    b: sp.Matrix  # joint viscous friction the operational-space law compensates

    @classmethod
    def for_dof(cls, n: int) -> Gains:
        scalar = dict(real=True, nonnegative=True)
        return cls(
            q_d=vector("q_d", n),
            k_p=matrix("K_p", n, n),
            k_d=matrix("K_d", n, n),
            x_d=vector("x_d", 2),
            k_t=matrix("K", 2, 2),
            d_t=matrix("D", 2, 2),
            d_null=matrix("D_null", n, n),
            k_s=sp.Symbol("k_s", **scalar),
            m_threshold=sp.Symbol("m_threshold", **scalar),
            eps=sp.Symbol("eps", **scalar),
            lam=sp.Symbol("lam", **scalar),
            k_i=matrix("K_I", n, n),
            dt=sp.Symbol("dt", **scalar),
            b=vector("b", n, nonnegative=True),
        )


@dataclass
class Model:
    params: RobotSymbols
    state: State
    gains: Gains
    sigma: sp.Matrix  # observer state: p(0) + integral
    tau_hat: sp.Matrix  # observer state: external torque estimate
    tau_ext: sp.Matrix  # true external torque (for the observer proofs)
    expr: dict[str, sp.Basic] = field(default_factory=dict)
    regressors: regressor.Regressors | None = None  # theta, ddq and Y, Yp, Yh (derive/regressor.py)
    timings: list[tuple[str, float]] = field(default_factory=list)

    @property
    def n(self) -> int:
        return self.params.n

    def __getitem__(self, name: str):
        return self.expr[name]

    def numeric(self, name: str, values: dict) -> sp.Basic:
        """An expression with robot parameters substituted (exact)."""
        return self.expr[name].xreplace(values)


def derive_model(n: int, log=None) -> Model:
    """Derive every expression of an n-link planar arm; log(stage, seconds) per stage."""
    if n < 2:
        raise ValueError(f"need at least 2 links, got {n}")
    p, s, k = RobotSymbols.for_dof(n), State.for_dof(n), Gains.for_dof(n)
    model = Model(
        params=p, state=s, gains=k, sigma=vector("sigma", n), tau_hat=vector("tau_hat", n), tau_ext=vector("tau_ext", n)
    )
    e = model.expr
    q, dq, tau = s.q, s.dq, s.tau

    def stage(name):
        class _Timer:
            def __enter__(self):
                self.t0 = time.perf_counter()

            def __exit__(self, *exc):
                dt = time.perf_counter() - self.t0
                model.timings.append((name, dt))
                if log:
                    log(name, dt)

        return _Timer()

    with stage("kinematics"):
        e["fk"] = kinematics.tcp_pose(q, p)
        e["jacobian"] = kinematics.jacobian(e["fk"], q)
        e["jacobian_translational"] = kinematics.translational(e["jacobian"])
        e["jacobian_dot"] = kinematics.jacobian_dot(e["jacobian"], q, dq)
        e["jacobian_dot_times_dq"] = (e["jacobian_dot"] * dq).applyfunc(sp.expand)
        e["tcp_velocity"] = e["jacobian"] * dq
    jt = e["jacobian_translational"]
    x, dx = e["fk"][:2, :], e["tcp_velocity"][:2, :]

    with stage("dynamics"):
        e["kinetic_energy"] = dynamics.kinetic_energy(q, dq, p)
        e["potential_energy"] = dynamics.potential_energy(q, p)
        e["lagrangian"] = dynamics.lagrangian(e["kinetic_energy"], e["potential_energy"])
        e["mass_matrix"] = dynamics.mass_matrix(e["kinetic_energy"], dq)
        e["coriolis_matrix"] = dynamics.coriolis_matrix(e["mass_matrix"], q, dq)
        e["gravity_torque"] = dynamics.gravity_torque(e["potential_energy"], q)
        e["momentum"] = dynamics.momentum(e["mass_matrix"], dq)
        e["forward_dynamics_rhs"] = dynamics.forward_dynamics_rhs(e["coriolis_matrix"], e["gravity_torque"], dq, tau)
        e["forward_dynamics"] = dynamics.forward_dynamics(e["mass_matrix"], e["forward_dynamics_rhs"])
    m_, c_, g_ = e["mass_matrix"], e["coriolis_matrix"], e["gravity_torque"]

    with stage("manipulability"):
        e["manipulability_squared"] = manipulability.manipulability_squared(jt)
        e["manipulability"] = manipulability.manipulability(jt)
        e["manipulability_gradient"] = manipulability.regularised_gradient(e["manipulability_squared"], q, k.eps)
        e["avoidance_potential"] = manipulability.avoidance_potential(
            e["manipulability_squared"], k.k_s, k.m_threshold, k.eps
        )
        e["singularity_avoidance"] = manipulability.avoidance_torque(e["avoidance_potential"], q)
        e["manipulability_report_squared"] = manipulability.manipulability_report_squared(q, p)
        e["manipulability_report"] = manipulability.manipulability_report(q, p)
        e["manipulability_report_gradient"] = manipulability.regularised_gradient(
            e["manipulability_report_squared"], q, k.eps
        )
        e["avoidance_potential_report"] = manipulability.avoidance_potential(
            e["manipulability_report_squared"], k.k_s, k.m_threshold, k.eps
        )
        e["singularity_avoidance_report"] = manipulability.avoidance_torque(e["avoidance_potential_report"], q)

    with stage("nullspace"):
        e["pseudo_inverse"] = nullspace.pseudo_inverse(jt, k.lam)
        e["nullspace_projector_static"] = nullspace.projector_static(jt, e["pseudo_inverse"])
        e["nullspace_projector"] = nullspace.projector_dynamic(jt, m_, k.lam)

    with stage("control"):
        n_dyn, n_static = e["nullspace_projector"], e["nullspace_projector_static"]
        e["gravity_compensation"] = control.gravity_compensation(g_)
        e["joint_pd"] = control.joint_pd(q, dq, k.q_d, k.k_p, k.k_d, g_)
        e["joint_pd_uncompensated"] = control.joint_pd(q, dq, k.q_d, k.k_p, k.k_d, sp.zeros(n, 1))
        e["cartesian_impedance"] = control.cartesian_impedance(jt, x, dx, k.x_d, k.k_t, k.d_t, g_)
        e["nullspace_damping"] = control.nullspace_damping(n_dyn, k.d_null, dq)
        e["nullspace_damping_static"] = control.nullspace_damping(n_static, k.d_null, dq)
        e["joint_pd_nullspace_damping"] = control.joint_pd_nullspace_damping(e["joint_pd"], n_dyn, k.d_null, dq)
        e["joint_pd_nullspace_damping_static"] = control.joint_pd_nullspace_damping(
            e["joint_pd"], n_static, k.d_null, dq
        )
        e["complete_control"] = control.complete_control(
            e["cartesian_impedance"], n_dyn, k.d_null, dq, e["singularity_avoidance"]
        )
        e["complete_control_static"] = control.complete_control(
            e["cartesian_impedance"], n_static, k.d_null, dq, e["singularity_avoidance"]
        )
        # The report's own 2.5.7 + Task 17: static projector and m = l1 l2 |sin q2|
        # (sign and regularisation corrected: errata 5 and 8).
        e["complete_control_report"] = control.complete_control(
            e["cartesian_impedance"], n_static, k.d_null, dq, e["singularity_avoidance_report"]
        )
        friction_dq = sp.Matrix([k.b[i] * dq[i] for i in range(n)])
        e["operational_space_control"] = control.operational_space_control(
            jt,
            e["jacobian_dot_times_dq"][:2, :],
            m_,
            (c_ * dq).applyfunc(sp.expand),
            g_,
            friction_dq,
            x,
            dx,
            k.x_d,
            k.k_t,
            k.d_t,
            k.lam,
            e["nullspace_damping"],
        )

    with stage("regressor"):
        reg = regressor.derive_regressors(m_, c_, g_, q, dq, s.ddq, p)
        model.regressors = reg
        e["torque_regressor"] = reg.torque
        e["momentum_regressor"] = reg.momentum
        e["momentum_rate_regressor"] = reg.momentum_rate

    with stage("observer"):
        e["momentum_rate"] = observer.momentum_rate(c_, g_, dq, tau, model.tau_ext)
        e["observer_integrand"] = observer.observer_integrand(c_, g_, dq, tau, model.tau_hat)
        e["observer_integrand_report"] = observer.observer_integrand(c_, g_, dq, tau, model.tau_hat, transpose=False)
        e["observer_init_sigma"] = e["momentum"]
        sigma_next, tau_hat_next = observer.observer_step(
            model.sigma, model.tau_hat, e["momentum"], c_, g_, dq, tau, k.k_i, k.dt
        )
        e["observer_step_sigma"] = sigma_next
        e["observer_step_tau_hat"] = tau_hat_next
    return model
