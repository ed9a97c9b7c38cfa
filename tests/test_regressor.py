"""The dynamic-parameter regressor (derive/regressor.py) and the base parameters.

Oracles: Pinocchio's computeJointTorqueRegressor (an independent library), a second symbolic derivation
of the report's arm straight from the energies written in theta, the model's M, C, g (themselves checked
against Pinocchio in test_pinocchio_oracle.py), a finite difference in time for the momentum form, and a
numeric rank / least-squares computation for the base parameters. The generated code of every function
equals the spec's expressions in test_codegen_equality.py (all targets).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from derive_helpers import ARM3, ARM4, NumericArm, arm
from test_pinocchio_oracle import FIVE_LINKS, pinocchio_arm

from derive import parse_robot, regressor
from derive.codegen.spec import build_spec

TOL = 1e-12
ROBOTS = {
    "arm3": lambda: arm(ARM3),
    "arm4": lambda: arm(ARM4),
    "arm5": lambda: NumericArm(parse_robot(FIVE_LINKS, "<arm5>")),
}
STATES = {"arm3": 200, "arm4": 200, "arm5": 200}


def _theta(a: NumericArm, seed: int) -> np.ndarray:
    """The robot file's theta with non-zero Coulomb friction and offsets (columns that a zero would hide)."""
    theta = np.array([float(v) for v in regressor.parameter_vector(a.robot)])
    rng = np.random.default_rng(seed)
    n = a.n
    theta[3 * n + 1 :: 3] = rng.uniform(0.1, 2.0, n)  # fc
    theta[3 * n + 2 :: 3] = rng.uniform(-1.0, 1.0, n)  # fo
    return theta


def _states(n: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-10, 10, n)


def _friction(theta: np.ndarray, n: int, dq: np.ndarray) -> np.ndarray:
    fv, fc, fo = theta[3 * n :: 3], theta[3 * n + 1 :: 3], theta[3 * n + 2 :: 3]
    return fv * dq + fc * np.sign(dq) + fo


@pytest.mark.parametrize("which", list(ROBOTS))
def test_torque_regressor_times_theta_is_the_joint_torque(which):
    """Y(q, dq, ddq) theta = M ddq + C dq + g + fv dq + fc sign(dq) + fo to 1e-12 at seeded states, with
    Coulomb and offset terms non-zero; a wrong column (a swapped mx/zz, a dropped friction sign) differs by
    the size of that term."""
    a = ROBOTS[which]()
    n, theta = a.n, _theta(a, 3)
    y = a.fn("torque_regressor", "q", "dq", "ddq")
    mass, cor, grav = a.fn("mass_matrix", "q"), a.fn("coriolis_matrix", "q", "dq"), a.fn("gravity_torque", "q")
    for q, dq, ddq in _states(n, STATES[which], 11):
        tau = mass(q) @ ddq + cor(q, dq) @ dq + grav(q) + _friction(theta, n, dq)
        np.testing.assert_allclose(y(q, dq, ddq) @ theta, tau, rtol=0, atol=TOL * (1 + np.abs(tau).max()))


@pytest.mark.parametrize("which", list(ROBOTS))
def test_rigid_columns_agree_with_pinocchio_joint_torque_regressor(which):
    """Our (m, mx, zz) columns of link i are Pinocchio's (m, m c_x, I_zz about the joint) columns of body i
    (its dynamic parameters [m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz] with the inertia at the body origin),
    entry by entry to 1e-10 at 100 seeded states; a column of the wrong parameter differs by O(1)."""
    pin = pytest.importorskip("pinocchio")
    a = ROBOTS[which]()
    n = a.n
    pm, _ = pinocchio_arm(a.robot)
    data = pm.createData()
    y = a.fn("torque_regressor", "q", "dq", "ddq")
    columns = [10 * i + k for i in range(n) for k in (0, 1, 9)]
    for q, dq, ddq in _states(n, 100, 12):
        y_pin = pin.computeJointTorqueRegressor(pm, data, q, dq, ddq)
        np.testing.assert_allclose(y(q, dq, ddq)[:, : 3 * n], y_pin[:, columns], rtol=0, atol=1e-10)


def _energy_form_torque(n: int, theta: sp.Matrix, q, dq, ddq, lengths, g0) -> sp.Matrix:
    """tau from the Lagrangian written directly in theta (module doc of derive/regressor.py), by
    Euler-Lagrange with d/dt f(q, dq) = f_q dq + f_dq ddq: a derivation that shares no step with the model."""
    angles = [sum(q[: i + 1], sp.Integer(0)) for i in range(n)]
    rates = [sum(dq[: i + 1], sp.Integer(0)) for i in range(n)]
    lagrangian = sp.Integer(0)
    for i in range(n):
        ox = sum((lengths[j] * sp.cos(angles[j]) for j in range(i)), sp.Integer(0))
        oy = sum((lengths[j] * sp.sin(angles[j]) for j in range(i)), sp.Integer(0))
        vx = sum((sp.diff(ox, q[k]) * dq[k] for k in range(n)), sp.Integer(0))
        vy = sum((sp.diff(oy, q[k]) * dq[k] for k in range(n)), sp.Integer(0))
        m, mx, zz = theta[3 * i], theta[3 * i + 1], theta[3 * i + 2]
        w = rates[i]
        t = m * (vx**2 + vy**2) / 2 + mx * w * (-vx * sp.sin(angles[i]) + vy * sp.cos(angles[i])) + zz * w**2 / 2
        v = g0 * (m * oy + mx * sp.sin(angles[i]))
        lagrangian += t - v
    out = []
    for k in range(n):
        p_k = sp.diff(lagrangian, dq[k])
        dt_p = sum((sp.diff(p_k, q[j]) * dq[j] + sp.diff(p_k, dq[j]) * ddq[j] for j in range(n)), sp.Integer(0))
        out.append(dt_p - sp.diff(lagrangian, q[k]))
    return sp.Matrix(out)


def test_report_arm_regressor_is_exactly_the_energy_form_euler_lagrange_torque():
    """For the report's arm, symbolically (general masses, coms, inertias and lengths): Y theta minus the
    rigid-body torque of a second derivation from the energies written in theta simplifies to 0, and
    Y theta with theta = (m, m r, I + m r^2) minus the model's M ddq + C dq + g expands to 0 (tau = Y theta
    exactly, not to rounding). A wrong coefficient anywhere leaves a non-zero remainder."""
    a = arm(ARM3)
    model, n = a.model, 3
    s, p = model.state, model.params
    reg = model.regressors
    y_rigid = reg.torque[:, : 3 * n]
    theta = reg.theta[: 3 * n, :]
    oracle = _energy_form_torque(n, theta, s.q, s.dq, s.ddq, p.length, p.gravity)
    remainder = (y_rigid * theta - oracle).applyfunc(lambda e: sp.trigsimp(sp.expand(sp.expand_trig(e))))
    assert remainder == sp.zeros(n, 1)
    physical = {}
    for i in range(n):
        m, r, inertia = p.mass[i], p.com[i], p.inertia[i]
        physical |= {theta[3 * i]: m, theta[3 * i + 1]: m * r, theta[3 * i + 2]: inertia + m * r**2}
    e = model.expr
    tau = e["mass_matrix"] * s.ddq + e["coriolis_matrix"] * s.dq + e["gravity_torque"]
    assert (y_rigid * theta.xreplace(physical) - tau).applyfunc(sp.expand) == sp.zeros(n, 1)


@pytest.mark.parametrize("which", ["arm3", "arm4"])
def test_momentum_regressors_give_p_and_the_observer_rate_and_integrate_to_the_torque(which):
    """Yp theta = M dq and Yh theta = C^T dq - g - tau_friction at seeded states (1e-12), and along a smooth
    trajectory d/dt (Yp theta) - Yh theta equals Y theta (central difference in time, 1e-6 relative): the
    q''-free form identification uses. A sign error in Yh (C dq for C^T dq, +friction) fails the third."""
    a = ROBOTS[which]()
    n, theta = a.n, _theta(a, 5)
    yp, yh = a.fn("momentum_regressor", "q", "dq"), a.fn("momentum_rate_regressor", "q", "dq")
    y = a.fn("torque_regressor", "q", "dq", "ddq")
    mom, cor, grav = a.fn("momentum", "q", "dq"), a.fn("coriolis_matrix", "q", "dq"), a.fn("gravity_torque", "q")
    for q, dq, _ in _states(n, 100, 13):
        np.testing.assert_allclose(yp(q, dq) @ theta, mom(q, dq), rtol=0, atol=TOL)
        rate = cor(q, dq).T @ dq - grav(q) - _friction(theta, n, dq)
        np.testing.assert_allclose(yh(q, dq) @ theta, rate, rtol=0, atol=TOL * (1 + np.abs(rate).max()))
    rng = np.random.default_rng(14)
    amp, freq, phase = rng.uniform(0.3, 1.0, n), rng.uniform(0.5, 2.0, n), rng.uniform(0, 2 * np.pi, n)

    def traj(t):
        arg = freq * t + phase
        return amp * np.sin(arg), amp * freq * np.cos(arg), -amp * freq**2 * np.sin(arg)

    h = 1e-5
    for t in np.linspace(0.1, 3.0, 25):
        q, dq, ddq = traj(t)
        p_plus, p_minus = (yp(*traj(t + s)[:2]) @ theta for s in (h, -h))
        lhs = (p_plus - p_minus) / (2 * h) - yh(q, dq) @ theta
        tau = y(q, dq, ddq) @ theta
        np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-6 * (1 + np.abs(tau).max()))


def _stacked(a: NumericArm, count: int, seed: int) -> np.ndarray:
    y = a.fn("torque_regressor", "q", "dq", "ddq")
    return np.vstack([y(q, dq, ddq) for q, dq, ddq in _states(a.n, count, seed)])


def _base(a: NumericArm) -> regressor.BaseParameters:
    return build_spec(a.model, a.robot).identification.base


@pytest.mark.parametrize("which, count", [("arm3", 15), ("arm4", 20), ("arm5", 25)])
def test_base_parameter_count_is_the_numeric_rank_and_k_is_the_least_squares_grouping(which, count):
    """The base-parameter count equals the numeric rank of Y stacked over 300 seeded states (SVD, 1e-9
    relative), the kept columns are independent (rank of Y[:, pivots] = count), every other column is
    Y[:, pivots] times K's column to 1e-9 (least squares on the samples: the numeric oracle of the exact
    grouping), and Yb theta_b = Y theta. A K entry off by a length, or a dependent column kept, fails."""
    a = ROBOTS[which]()
    base = _base(a)
    assert base.count == count
    stacked = _stacked(a, 300 if which != "arm5" else 120, 15)
    sv = np.linalg.svd(stacked, compute_uv=False)
    assert int(np.sum(sv > 1e-9 * sv[0])) == count
    kept = stacked[:, list(base.pivots)]
    assert np.linalg.matrix_rank(kept, tol=1e-9 * sv[0]) == count
    k = np.array([[float(v) for v in row] for row in base.k_exact])
    coeffs, *_ = np.linalg.lstsq(kept, stacked, rcond=None)
    np.testing.assert_allclose(coeffs, k, rtol=0, atol=1e-9)
    theta = _theta(a, 7)
    np.testing.assert_allclose(kept @ (k @ theta), stacked @ theta, rtol=0, atol=1e-10 * np.abs(stacked @ theta).max())


def test_report_arm_base_parameters_are_the_classic_grouping():
    """For a planar chain the masses of the outer links fold into the link before them (Khalil & Dombre's
    grouping): zz_iR = zz_i + l_i^2 (m_{i+1} + ... + m_n), mx_iR = mx_i + l_i (m_{i+1} + ... + m_n) for
    i < n, mx_n, zz_n and the 9 friction terms kept, m_1..m_n in no base parameter: 15 for the report's arm.
    K is symbolic in the lengths (the closed form above, not the file's numbers)."""
    a = arm(ARM3)
    base = _base(a)
    n, names, p = 3, regressor.parameter_names(3), a.model.params
    theta = dict(zip(names, a.model.regressors.theta))
    expected = {}
    for i in range(n):
        outer = sum((theta[f"m{j + 1}"] for j in range(i + 1, n)), sp.Integer(0))
        tag = "R" if i < n - 1 else ""
        expected[f"mx{i + 1}{tag}"] = theta[f"mx{i + 1}"] + p.length[i] * outer
        expected[f"zz{i + 1}{tag}"] = theta[f"zz{i + 1}"] + p.length[i] ** 2 * outer
    for i in range(n):
        for k in regressor.FRICTION:
            expected[f"{k}{i + 1}"] = theta[f"{k}{i + 1}"]
    got = {base.names[b]: (base.k[b, :] * a.model.regressors.theta)[0] for b in range(base.count)}
    assert set(got) == set(expected)
    for name, value in expected.items():
        assert sp.expand(got[name] - value) == 0, name
    assert base.k_exact[1][3] == Fraction(1, 9)  # zz1R's m2 coefficient at l1 = 1/3


def test_without_gravity_the_first_links_first_moment_is_not_identifiable():
    """With gravity 0 (a horizontal arm) mx1R no longer acts on any torque (it entered only through g): the
    count drops from 15 to 14 for three links, in agreement with the numeric rank; the pivots are found at
    the file's values, not only for generic ones."""
    data = {
        "name": "flat3",
        "gravity": 0,
        "links": [{"length": 0.4, "mass": 2, "com": 0.2, "inertia": 0.03, "damping": 0.1}] * 3,
    }
    a = NumericArm(parse_robot(data, "<flat3>"))
    base = _base(a)
    assert base.count == 14
    assert "mx1R" not in base.names and "mx1" not in base.names
    stacked = _stacked(a, 200, 16)
    sv = np.linalg.svd(stacked, compute_uv=False)
    assert int(np.sum(sv > 1e-9 * sv[0])) == 14


def test_parameter_vector_of_a_robot_file_is_exact():
    """theta of the report's arm from its file, exactly: m = 3, mx = m r = 1/2, zz = I + m r^2 = 1/36 + 1/12
    = 1/9 (a uniform rod's m l^2 / 3), fv = damping = 1, fc = fo = 0."""
    theta = regressor.parameter_vector(arm(ARM3).robot)
    assert theta[:3] == (Fraction(3), Fraction(1, 2), Fraction(1, 9))
    assert theta[9:12] == (Fraction(1), Fraction(0), Fraction(0))
    assert regressor.parameter_names(3)[:3] == ("m1", "mx1", "zz1")
