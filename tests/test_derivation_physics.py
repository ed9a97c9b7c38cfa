"""Physics identities of the derived model, for the report's arm (arm3) and
the 4-link unequal arm (arm4): symbolic where decidable, otherwise at
N_STATES seeded random states against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from derive_helpers import ARM3, ARM4, N_STATES, arm, assert_close, assert_trig_identity, at, model, random_states

from derive.kinematics import time_derivative

ARMS = pytest.mark.parametrize("path", [ARM3, ARM4], ids=["arm3", "arm4"])


def _fd_jacobian(f, q, h=1e-6):
    """Central-difference Jacobian of a vector function of q (columns = joints)."""
    cols = []
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        cols.append((f(q + e) - f(q - e)) / (2 * h))
    return np.stack(cols, axis=-1)


# ---------------------------------------------------------------- mass matrix


@pytest.mark.parametrize("n", [3, 4])
def test_mass_matrix_is_symmetric(n):
    mass = model(n)["mass_matrix"]
    for i in range(n):
        for j in range(i + 1, n):
            assert sp.expand(mass[i, j] - mass[j, i]) == 0, f"M[{i},{j}] - M[{j},{i}] = {mass[i, j] - mass[j, i]}"


@ARMS
def test_mass_matrix_is_positive_definite(path):
    a = arm(path)
    mass = a.fn("mass_matrix", "q")
    for q, _ in random_states(a.n, seed=11):
        eig = np.linalg.eigvalsh(mass(q))
        assert eig[0] > 1e-4, f"smallest eigenvalue of M{at(q)} is {eig[0]:.3g}"


def test_kinetic_energy_is_half_dq_m_dq():
    m = model(3)
    q, dq = m.state.q, m.state.dq
    assert_trig_identity(
        "T - 1/2 dq^T M dq", m["kinetic_energy"], (sp.Rational(1, 2) * dq.T * m["mass_matrix"] * dq)[0], q
    )


@pytest.mark.parametrize("n", [3, 4])
def test_mdot_minus_2c_is_skew(n):
    m = model(n)
    q, dq = m.state.q, m.state.dq
    s = time_derivative(m["mass_matrix"], q, dq) - 2 * m["coriolis_matrix"]
    assert_trig_identity("(M dot - 2 C) + (M dot - 2 C)^T", s + s.T, sp.zeros(n, n), q)


# ---------------------------------------------------------------- kinematics


@ARMS
def test_jacobian_equals_finite_difference_of_fk(path):
    a = arm(path)
    fk, jac = a.fn("fk", "q"), a.fn("jacobian", "q")
    for q, _ in random_states(a.n, seed=12):
        assert_close("J", jac(q), _fd_jacobian(fk, q), atol=1e-8, where=at(q))


@ARMS
def test_jacobian_dot_equals_finite_difference_of_jacobian_along_dq(path):
    a = arm(path)
    jac, jdot, jdot_dq = (
        a.fn("jacobian", "q"),
        a.fn("jacobian_dot", "q", "dq"),
        a.fn("jacobian_dot_times_dq", "q", "dq"),
    )
    h = 1e-6
    for q, dq in random_states(a.n, seed=13):
        expected = (jac(q + h * dq) - jac(q - h * dq)) / (2 * h)
        assert_close("J dot", jdot(q, dq), expected, atol=1e-7, where=at(q, dq))
        assert_close("J dot dq", jdot_dq(q, dq), jdot(q, dq) @ dq, atol=1e-12, where=at(q, dq))


def test_pose_jacobian_determinant_is_l1_l2_sin_q2():
    """det of the 3 x 3 pose Jacobian of a planar 3R arm is l1 l2 sin q2 (used by erratum 2)."""
    m = model(3)
    q, p = m.state.q, m.params
    assert_trig_identity("det J - l1 l2 sin q2", m["jacobian"].det(), p.length[0] * p.length[1] * sp.sin(q[1]), q)


# ---------------------------------------------------------------- manipulability


def test_manipulability_squared_equals_det_j_jt():
    m = model(3)
    jt = m["jacobian_translational"]
    assert_trig_identity("m^2 - det(J J^T)", m["manipulability_squared"], (jt * jt.T).det(), m.state.q)


@ARMS
def test_manipulability_equals_numpy_sqrt_det_j_jt(path):
    a = arm(path)
    manip, jac = a.fn("manipulability", "q"), a.fn("jacobian_translational", "q")
    for q, _ in random_states(a.n, seed=14):
        jt = jac(q)
        assert_close("m", manip(q), np.sqrt(np.linalg.det(jt @ jt.T)), atol=1e-12, rtol=1e-10, where=at(q))


@ARMS
@pytest.mark.parametrize("eps", [0.0, 0.05])
def test_manipulability_gradient_equals_finite_difference(path, eps):
    """grad sqrt(m^2 + eps^2) by central differences; eps = 0 is the exact gradient of m."""
    a = arm(path)
    manip, grad = a.fn("manipulability", "q"), a.fn("manipulability_gradient", "q", "eps")
    smooth = lambda q: np.sqrt(manip(q) ** 2 + eps**2)  # noqa: E731
    for q, _ in random_states(a.n, seed=15):
        if manip(q) < 1e-3:
            continue  # |m| has a kink at m = 0
        assert_close(
            "grad m", grad(q, eps), _fd_jacobian(lambda x: np.atleast_1d(smooth(x)), q)[0], atol=1e-8, where=at(q)
        )


def test_report_manipulability_gradient_equals_finite_difference():
    a = arm()
    manip, grad = a.fn("manipulability_report", "q"), a.fn("manipulability_report_gradient", "q", "eps")
    for q, _ in random_states(3, seed=16):
        assert_close(
            "grad m_kin", grad(q, 0.0), _fd_jacobian(lambda x: np.atleast_1d(manip(x)), q)[0], atol=1e-8, where=at(q)
        )


def test_avoidance_torque_is_minus_finite_difference_gradient_of_its_potential():
    """tau = -dU/dq, U = 1/2 k_s / (m^2 + eps), with the exact manipulability."""
    a = arm()
    pot = a.fn("avoidance_potential", "q", "k_s", "m_threshold", "eps")
    tau = a.fn("singularity_avoidance", "q", "k_s", "m_threshold", "eps")
    rng = np.random.default_rng(17)
    checked = 0
    for q, _ in random_states(3, seed=171):
        q[1:] = rng.uniform(-0.6, 0.6, 2)
        k_s, m_th, eps = rng.uniform(0.1, 2.0), 0.1, rng.choice([0.0, 1e-4])
        u = lambda x: np.atleast_1d(pot(x, k_s, m_th, eps))  # noqa: E731
        h = 1e-7
        near = [u(q + h * e)[0] for e in np.vstack([np.eye(3), -np.eye(3)])]
        if u(q)[0] == 0 or min(near) == 0:  # outside, or within h of the threshold
            continue
        fd = -_fd_jacobian(u, q, h=h)[0]
        checked += 1
        assert_close("tau_sing", tau(q, k_s, m_th, eps), fd, atol=1e-6, rtol=1e-6, where=at(q))
    assert checked > 20, f"only {checked} states inside the threshold"


# ---------------------------------------------------------------- nullspace


@ARMS
def test_nullspace_projectors_are_idempotent(path):
    a = arm(path)
    dyn, static = a.fn("nullspace_projector", "q", "lam"), a.fn("nullspace_projector_static", "q", "lam")
    jac = a.fn("jacobian_translational", "q")
    for q, _ in random_states(a.n, seed=18):
        n_dyn, n_st = dyn(q, 0.0), static(q, 0.0)
        assert_close("N^2 - N (dynamic)", n_dyn @ n_dyn, n_dyn, atol=1e-9, where=at(q))
        assert_close("N^2 - N (static)", n_st @ n_st, n_st, atol=1e-9, where=at(q))
        assert_close("N_static - N_static^T", n_st, n_st.T, atol=1e-12, where=at(q))
        assert_close("N_static J^T", n_st @ jac(q).T, np.zeros((a.n, 2)), atol=1e-9, where=at(q))


def test_damped_expressions_are_finite_at_the_stretched_singularity():
    """At q2 = q3 = 0 (J J^T singular) the damped pseudo-inverse, both projectors, the
    regularised gradients and both avoidance torques stay finite for lam, eps > 0."""
    a = arm()
    for q in (np.array([0.3, 0.0, 0.0]), np.array([-1.2, 0.0, np.pi]), np.array([2.0, 0.0, 0.0])):
        values = {
            "pseudo_inverse": a.fn("pseudo_inverse", "q", "lam")(q, 0.05),
            "nullspace_projector": a.fn("nullspace_projector", "q", "lam")(q, 0.05),
            "nullspace_projector_static": a.fn("nullspace_projector_static", "q", "lam")(q, 0.05),
            "manipulability_gradient": a.fn("manipulability_gradient", "q", "eps")(q, 1e-3),
            "manipulability_report_gradient": a.fn("manipulability_report_gradient", "q", "eps")(q, 1e-3),
            "singularity_avoidance": a.fn("singularity_avoidance", "q", "k_s", "m_threshold", "eps")(q, 1.0, 0.1, 1e-6),
            "singularity_avoidance_report": a.fn("singularity_avoidance_report", "q", "k_s", "m_threshold", "eps")(
                q, 1.0, 0.1, 1e-6
            ),
        }
        for name, value in values.items():
            assert np.all(np.isfinite(value)), f"{name}{at(q)} is not finite: {value}"


def test_damped_pseudo_inverse_tends_to_exact_as_lam_vanishes():
    a = arm()
    pinv = a.fn("pseudo_inverse", "q", "lam")
    for q, _ in random_states(3, count=20, seed=19):
        exact = pinv(q, 0.0)
        errors = [np.max(np.abs(pinv(q, lam) - exact)) for lam in (1e-2, 1e-3)]
        assert errors[1] < errors[0] / 50, f"damped J+ does not converge as lam^2{at(q)}: {errors}"


# ---------------------------------------------------------------- dynamics


@ARMS
def test_forward_dynamics_solves_the_equation_of_motion(path):
    a = arm(path)
    fd, mass = a.fn("forward_dynamics", "q", "dq", "tau"), a.fn("mass_matrix", "q")
    cor, grav = a.fn("coriolis_matrix", "q", "dq"), a.fn("gravity_torque", "q")
    rng = np.random.default_rng(20)
    for q, dq in random_states(a.n, seed=201):
        tau = rng.uniform(-20, 20, a.n)
        residual = mass(q) @ fd(q, dq, tau) + cor(q, dq) @ dq + grav(q) - tau
        assert_close("M ddq + C dq + g - tau", residual, np.zeros(a.n), atol=1e-9, where=at(q, dq))


@ARMS
def test_energy_rate_equals_joint_power(path):
    """d/dt (T + V) = dq^T tau along q'' = forward_dynamics: E by central differences
    along (dq, ddq), from the energies (not from M). V and the dynamics change together
    (g = dV/dq), so V's sign and zero are pinned by the next test."""
    a = arm(path)
    energy = a.expr_fn(a.model["kinetic_energy"] + a.model["potential_energy"], "q", "dq")
    fd = a.fn("forward_dynamics", "q", "dq", "tau")
    rng, h = np.random.default_rng(21), 1e-6
    for q, dq in random_states(a.n, seed=211):
        tau = rng.uniform(-20, 20, a.n)
        ddq = fd(q, dq, tau)
        rate = (energy(q + h * dq, dq + h * ddq) - energy(q - h * dq, dq - h * ddq)) / (2 * h)
        assert_close("dE/dt - dq.tau", rate, dq @ tau, atol=1e-6, rtol=1e-7, where=at(q, dq))


def _com_heights(robot, q: np.ndarray) -> np.ndarray:
    """y of each link's centre of mass, written out by hand (not derive's kinematics)."""
    theta = np.cumsum(q)
    lengths = np.array([float(link.length) for link in robot.links])
    coms = np.array([float(link.com) for link in robot.links])
    joint_y = np.concatenate([[0.0], np.cumsum(lengths * np.sin(theta))[:-1]])
    return joint_y + coms * np.sin(theta)


@ARMS
def test_potential_energy_is_the_weight_times_the_com_heights(path):
    """V(q) = sum_i m_i g0 y_ci (gravity along -y, zero at the base height), fixed by physical facts
    a flipped or shifted V fails: hanging straight down it is -g0 sum_i m_i (l_1 + .. + l_i-1 + c_i),
    the lowest of all sampled q; turning the hanging arm's last joint by 180 deg lifts only that
    link's centre of mass, by 2 c_n, so V rises by m_n g0 2 c_n; and V equals the hand-written
    com-height sum at random states."""
    a = arm(path)
    r, n, pot = a.robot, a.n, a.expr_fn(a.model["potential_energy"], "q")
    g0 = float(r.gravity)
    masses = np.array([float(link.mass) for link in r.links])
    down = np.concatenate([[-np.pi / 2], np.zeros(n - 1)])
    depth = np.cumsum([float(link.length) for link in r.links]) - [float(link.length - link.com) for link in r.links]
    assert_close("V(hanging)", pot(down), -g0 * masses @ depth, atol=1e-12, rtol=1e-14)
    lifted = down.copy()
    lifted[-1] = np.pi
    lift = 2 * float(r.links[-1].com)
    assert_close(
        "V(last link turned up) - V(hanging)", pot(lifted) - pot(down), masses[-1] * g0 * lift, atol=1e-12, rtol=1e-12
    )
    for q, _ in random_states(n, seed=24):
        assert pot(q) > pot(down), f"V{at(q)} = {pot(q):.6f} is not above V(hanging) = {pot(down):.6f}"
        assert_close("V", pot(q), g0 * masses @ _com_heights(r, q), atol=1e-12, rtol=1e-13, where=at(q))


@ARMS
def test_gravity_torque_is_the_weight_seen_through_the_com_jacobians(path):
    """g(q) = sum_i J_ci^T (0, m_i g0): the joint torque holding each link's weight,
    with the COM Jacobians by finite differences of the COM positions."""
    a = arm(path)
    r, grav = a.robot, a.fn("gravity_torque", "q")

    def com(q, i):
        theta = np.cumsum(q)
        joints = np.concatenate([[0.0], np.cumsum([float(link.length) * np.cos(t) for link, t in zip(r.links, theta)])])
        joints_y = np.concatenate(
            [[0.0], np.cumsum([float(link.length) * np.sin(t) for link, t in zip(r.links, theta)])]
        )
        c = float(r.links[i].com)
        return np.array([joints[i] + c * np.cos(theta[i]), joints_y[i] + c * np.sin(theta[i])])

    for q, _ in random_states(a.n, seed=22):
        expected = sum(
            _fd_jacobian(lambda x: com(x, i), q).T @ np.array([0.0, float(r.links[i].mass * r.gravity)])
            for i in range(a.n)
        )
        assert_close("g", grav(q), expected, atol=1e-7, where=at(q))


def test_hanging_straight_down_is_the_rest_position_of_task_2():
    """g([-90, 0, 0] deg) = 0 and it is the minimum of V (every other sampled q is higher)."""
    a = arm()
    grav = a.fn("gravity_torque", "q")
    pot = a.expr_fn(a.model["potential_energy"], "q")
    down = np.deg2rad([-90.0, 0.0, 0.0])
    assert_close("g(hanging)", grav(down), np.zeros(3), atol=1e-12)
    lowest = pot(down)
    for q, _ in random_states(3, count=N_STATES, seed=23):
        assert pot(q) > lowest, f"V{at(q)} = {pot(q):.6f} is not above V(hanging) = {lowest:.6f}"
