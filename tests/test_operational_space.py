"""The operational-space law (operational_space_control, an extension beyond the
report): it decouples the TCP from the nullspace, which the report's 2.5.7 does
not (erratum 12).

The oracle is the plant itself: the generated forward dynamics with the joint
friction added, so x'' = Jt q'' + Jt' q' of the closed loop is computed from M,
C, g and the Jacobians, not from the law's own expression. Seeded states away
from the stretched/folded singularities (|sin q2| > 0.2), random full gains.
"""

from __future__ import annotations

import warnings

import numpy as np
from sim_helpers import numpy_module

SEED = 20261214
STATES = 300


ARM = numpy_module()


def _states():
    rng = np.random.default_rng(SEED)
    for _ in range(STATES):
        q = rng.uniform(-np.pi, np.pi, 3)
        if abs(np.sin(q[1])) < 0.2:
            continue
        yield (
            q,
            rng.uniform(-3, 3, 3),
            rng.uniform(-1, 1, 2),
            rng.uniform(-60, 60, (2, 2)),
            rng.uniform(-20, 20, (2, 2)),
            rng.uniform(0, 3, 3),
            rng.uniform(-5, 5, (3, 3)),
        )


def _law(q, dq, x_d, k, d, b, d_null, lam=0.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # lam = 0 warns: the exact law, away from singularities here
        return ARM.operational_space_control(q, dq, x_d, k, d, b, d_null, lam)


def _tcp_acceleration(q, dq, tau, b):
    """x'' of the plant M q'' + C q' + g = tau - b q' under tau."""
    ddq = ARM.forward_dynamics(q, dq, tau - b * dq)
    return ARM.jacobian(q)[:2] @ ddq + ARM.jacobian_dot(q, dq)[:2] @ dq


def test_operational_space_law_makes_the_tcp_follow_the_impedance_force_exactly():
    worst, where = 0.0, None
    for q, dq, x_d, k, d, b, d_null in _states():
        tau = _law(q, dq, x_d, k, d, b, d_null)
        want = k @ (x_d - ARM.fk(q)[:2]) - d @ (ARM.jacobian(q)[:2] @ dq)
        err = np.abs(_tcp_acceleration(q, dq, tau, b) - want).max() / max(1.0, np.abs(want).max())
        if err > worst:
            worst, where = err, q
    assert worst < 1e-10, f"x'' differs from K (x_d - x) - D dx by {worst:.3g} (relative) at q = {where}"


def test_its_nullspace_damping_adds_no_tcp_acceleration():
    worst = 0.0
    for q, dq, x_d, k, d, b, d_null in _states():
        delta = _law(q, dq, x_d, k, d, b, d_null) - _law(q, dq, x_d, k, d, b, np.zeros((3, 3)))
        assert np.abs(delta).max() > 1e-6 or np.abs(dq).max() < 1e-3, f"D_null had no effect at q = {q}"
        ddq = np.linalg.solve(ARM.mass_matrix(q), delta)
        worst = max(worst, np.abs(ARM.jacobian(q)[:2] @ ddq).max() / max(1.0, np.abs(delta).max()))
    assert worst < 1e-12, f"J M^-1 (tau(D_null) - tau(0)) reaches {worst:.3g} (relative)"


def test_without_its_friction_model_the_tcp_is_no_longer_decoupled():
    """b is used: compensating b = 0 while the plant has friction leaves J M^-1 B dq in x''."""
    worst = 0.0
    for q, dq, x_d, k, d, b, d_null in _states():
        tau = _law(q, dq, x_d, k, d, np.zeros(3), d_null)
        want = k @ (x_d - ARM.fk(q)[:2]) - d @ (ARM.jacobian(q)[:2] @ dq)
        worst = max(worst, np.abs(_tcp_acceleration(q, dq, tau, b) - want).max())
    assert worst > 1e-2, f"uncompensated friction moved x'' by only {worst:.3g} m/s^2"


def test_lam_keeps_it_finite_at_the_stretched_singularity():
    q = np.array([0.3, 0.0, 0.0])
    tau = _law(
        q,
        np.array([0.5, -0.2, 0.1]),
        np.array([0.5, 0.2]),
        15 * np.eye(2),
        4 * np.eye(2),
        np.ones(3),
        5 * np.eye(3),
        lam=1e-3,
    )
    assert np.all(np.isfinite(tau)), f"tau = {tau} at q2 = q3 = 0 with lam = 1e-3"
