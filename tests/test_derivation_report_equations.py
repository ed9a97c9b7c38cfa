"""Each closed-form equation of the report's sections 2.2-2.5 against the
derived expressions of the report's arm (arm3).

Symbolic where the identity is decidable (trigonometric polynomials are
reduced to a normal form, see derive_helpers.trig_normal_form); otherwise
numerically at N_STATES seeded random states against an independent
construction (numpy linear algebra, finite differences). Where the report is
wrong, the corrected form is checked here and the report's form in
test_errata.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from derive_helpers import (
    N_STATES,
    arm,
    assert_close,
    assert_trig_identity,
    at,
    model,
    random_spd,
    random_states,
    simulate_observer,
)

from derive import control, observer
from derive.gain_design import damping_sqrt_design
from derive.kinematics import time_derivative


def _m3():
    return model(3)


def _gains(seed: int, n: int = 3):
    rng = np.random.default_rng(seed)
    return rng, dict(q_d=rng.uniform(-np.pi, np.pi, n), K_p=random_spd(rng, n), K_d=random_spd(rng, n, 0.1, 20.0))


# ---------------------------------------------------------------- 2.2 joint control


def test_joint_pd_is_the_law_of_problem_2_2_1():
    m = _m3()
    k, q, dq = m.gains, m.state.q, m.state.dq
    report = -k.k_p * (q - k.q_d) - k.k_d * dq + m["gravity_torque"]
    assert_trig_identity("joint_pd - (-K_p (q - q_d) - K_d dq + g)", m["joint_pd"], report, q)


def test_joint_pd_closed_loop_is_the_dynamics_of_problem_2_2_2():
    """M q'' + (C + K_d) q' + K_p (q - q_d) = 0 with q'' from the forward dynamics."""
    a = arm()
    fd, law = a.fn("forward_dynamics", "q", "dq", "tau"), a.fn("joint_pd", "q", "dq", "q_d", "K_p", "K_d")
    mass, cor = a.fn("mass_matrix", "q"), a.fn("coriolis_matrix", "q", "dq")
    rng, gains = _gains(22)
    for q, dq in random_states(3, seed=221):
        ddq = fd(q, dq, law(q, dq, gains["q_d"], gains["K_p"], gains["K_d"]))
        residual = mass(q) @ ddq + (cor(q, dq) + gains["K_d"]) @ dq + gains["K_p"] @ (q - gains["q_d"])
        assert_close("M ddq + (C + K_d) dq + K_p (q - q_d)", residual, np.zeros(3), atol=1e-9, where=at(q, dq))


def test_square_root_damping_is_the_design_of_problem_2_2_3():
    """M0^-1 K_d = 2 zeta sqrt(M0^-1 K_p): its square is 4 zeta^2 M0^-1 K_p and its
    eigenvalues are the positive 2 zeta omega_i (the principal root)."""
    a = arm()
    mass = a.fn("mass_matrix", "q")
    rng = np.random.default_rng(223)
    for q, _ in random_states(3, count=N_STATES, seed=2231):
        m0, k_p, zeta = mass(q), random_spd(rng, 3), rng.uniform(0.1, 2.0)
        half = np.linalg.solve(m0, damping_sqrt_design(m0, k_p, zeta)) / (2 * zeta)
        assert_close(
            "(M0^-1 K_d / 2 zeta)^2 vs M0^-1 K_p",
            half @ half,
            np.linalg.solve(m0, k_p),
            atol=1e-10,
            rtol=1e-10,
            where=at(q),
        )
        omega = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m0, k_p)).real))
        assert_close(
            "eigenvalues of M0^-1 K_d / 2 zeta",
            np.sort(np.linalg.eigvals(half).real),
            omega,
            atol=1e-9,
            rtol=1e-9,
            where=at(q),
        )


# ---------------------------------------------------- 2.3 Cartesian impedance


def test_tcp_force_maps_to_joint_torque_by_jacobian_transpose_problem_2_3_1():
    """tau = J^T F from virtual work: d(F . x(q))/dq, differentiated here, not taken from J."""
    m = _m3()
    q = m.state.q
    force = sp.Matrix(sp.symbols("F_x F_y", real=True))
    work = (force.T * m["fk"][:2, :])[0]
    by_virtual_work = sp.Matrix([work.diff(qi) for qi in q])
    assert_trig_identity("d(F.x)/dq - J_t^T F", by_virtual_work, m["jacobian_translational"].T * force, q)
    assert m["jacobian_translational"] == m["jacobian"][:2, :]


def test_tcp_velocity_is_the_time_derivative_of_fk():
    m = _m3()
    q, dq = m.state.q, m.state.dq
    assert_trig_identity("tcp_velocity - d/dt fk", m["tcp_velocity"], time_derivative(m["fk"], q, dq), q)


def test_cartesian_impedance_is_problem_2_3_4_plus_gravity_compensation():
    """tau = J^T (F_K + F_D) + g with F_K = -K (x - x_d) (2.3.2), F_D = -D x' (2.3.3,
    regulation x_d' = 0); the + g is erratum 9 (test_errata)."""
    m = _m3()
    k, q, dq = m.gains, m.state.q, m.state.dq
    x = m["fk"][:2, :]
    x_dot = time_derivative(x, q, dq)
    f_spring, f_damper = -k.k_t * (x - k.x_d), -k.d_t * x_dot
    report = m["jacobian_translational"].T * (f_spring + f_damper)
    assert_trig_identity(
        "cartesian_impedance - (J^T (F_K + F_D) + g)", m["cartesian_impedance"], report + m["gravity_torque"], q
    )
    assert control.cartesian_force(x, x_dot, k.x_d, k.k_t, k.d_t) == f_spring + f_damper


def test_impedance_spring_torque_is_minus_gradient_of_spring_energy():
    """For a symmetric K_t (as 2.3.2 requires) J^T F_K = -d/dq 1/2 (x - x_d)^T K_t (x - x_d):
    the law is the potential force of a Cartesian spring."""
    m = _m3()
    k, q = m.gains, m.state.q
    k_sym = sp.Matrix(2, 2, lambda i, j: k.k_t[min(i, j), max(i, j)])
    err = m["fk"][:2, :] - k.x_d
    energy = (sp.Rational(1, 2) * err.T * k_sym * err)[0]
    spring_torque = m["jacobian_translational"].T * (-k_sym * err)
    assert_trig_identity("J^T F_K + dV_spring/dq", spring_torque, -sp.Matrix([energy.diff(qi) for qi in q]), q)


# ---------------------------------------------------------- 2.4 collision detection


def test_mdot_equals_c_plus_c_transpose_used_in_problem_2_4_3():
    m = _m3()
    q, dq = m.state.q, m.state.dq
    c = m["coriolis_matrix"]
    assert_trig_identity("M dot - (C + C^T)", time_derivative(m["mass_matrix"], q, dq), c + c.T, q)


def test_momentum_rate_is_problem_2_4_3():
    """p' = d/dt (M q') along the dynamics with an external torque equals
    C^T q' + tau + tau_ext - g; M dot by central differences of M along q'."""
    a = arm()
    rate = a.fn("momentum_rate", "q", "dq", "tau", "tau_ext")
    mass, fd = a.fn("mass_matrix", "q"), a.fn("forward_dynamics", "q", "dq", "tau")
    rng, h = np.random.default_rng(243), 1e-5
    for q, dq in random_states(3, seed=2431):
        tau, tau_ext = rng.uniform(-20, 20, 3), rng.uniform(-5, 5, 3)
        m_dot = (mass(q + h * dq) - mass(q - h * dq)) / (2 * h)
        p_dot = m_dot @ dq + mass(q) @ fd(q, dq, tau + tau_ext)
        assert_close("p dot", rate(q, dq, tau, tau_ext), p_dot, atol=1e-7, where=at(q, dq))


def test_observer_error_dynamics_are_first_order_problem_2_4_5():
    """tau_hat' = K_I (p' - (tau + C^T q' - g + tau_hat)) = K_I (tau_ext - tau_hat)."""
    m = _m3()
    rate = observer.observer_rate(m.gains.k_i, m["momentum_rate"], m["observer_integrand"])
    expected = m.gains.k_i * (m.tau_ext - m.tau_hat)
    assert (rate - expected).applyfunc(sp.expand) == sp.zeros(3, 1), "observer error dynamics are not decoupled"


def test_discrete_observer_converges_to_first_order_response_of_problem_2_4_5():
    """observer_step along a simulated motion with a constant external torque
    tracks tau_ext (1 - exp(-K_I t)), the solution of 2.4.5, with an error that
    shrinks in proportion to dt (explicit Euler integral: first order)."""
    tau_ext, k_i = np.array([1.5, -1.0, 0.5]), 10.0
    errors = {}
    for dt in (1e-3, 2.5e-4):
        t, tau_hat, fastest = simulate_observer(arm(), dt, 1.5, tau_ext, k_i=k_i)
        assert fastest > 0.5, f"the arm hardly moved (max |dq| {fastest:.3f}): the check would be vacuous"
        expected = (1 - np.exp(-k_i * t))[:, None] * tau_ext
        errors[dt] = np.max(np.abs(tau_hat - expected))
        worst = np.unravel_index(np.argmax(np.abs(tau_hat - expected)), tau_hat.shape)
        assert errors[dt] < 0.05 * np.max(np.abs(tau_ext)), (
            f"dt = {dt}: tau_hat[{worst[1]}] at t = {t[worst[0]]:.4f} s is {tau_hat[worst]:.5f}, "
            f"first-order response {expected[worst]:.5f}"
        )
    ratio = errors[1e-3] / errors[2.5e-4]
    assert 3.0 < ratio < 5.5, f"error ratio for dt / 4 is {ratio:.2f} ({errors}), expected ~4 (first order)"


# -------------------------------------------------------- 2.5 nullspace optimisation


def test_dynamic_projector_satisfies_problem_2_5_1():
    """J M^-1 N = 0, and adding N tau0 to any torque leaves the TCP acceleration unchanged."""
    a = arm()
    proj, jac = a.fn("nullspace_projector", "q", "lam"), a.fn("jacobian_translational", "q")
    mass, fd = a.fn("mass_matrix", "q"), a.fn("forward_dynamics", "q", "dq", "tau")
    rng = np.random.default_rng(251)
    for q, dq in random_states(3, seed=2511):
        n, jt = proj(q, 0.0), jac(q)
        assert_close("J M^-1 N", jt @ np.linalg.solve(mass(q), n), np.zeros((2, 3)), atol=1e-10, where=at(q))
        tau, tau0 = rng.uniform(-20, 20, 3), rng.uniform(-20, 20, 3)
        change = jt @ (fd(q, dq, tau + n @ tau0) - fd(q, dq, tau))
        assert_close("TCP acceleration change from N tau0", change, np.zeros(2), atol=1e-9, where=at(q, dq))


def test_pseudo_inverse_is_a_right_inverse_problem_2_5_2():
    m = _m3()
    q, jt = m.state.q, m["jacobian_translational"]
    assert_trig_identity("J J+ - I", jt * m["pseudo_inverse"].subs(m.gains.lam, 0), sp.eye(2), q)


def test_pseudo_inverse_equals_numpy_pinv():
    a = arm()
    pinv, jac = a.fn("pseudo_inverse", "q", "lam"), a.fn("jacobian_translational", "q")
    for q, _ in random_states(3, seed=2521):
        assert_close("J+", pinv(q, 0.0), np.linalg.pinv(jac(q)), atol=1e-9, rtol=1e-9, where=at(q))


def test_damped_pseudo_inverse_is_damped_least_squares():
    """J^T (J J^T + lam^2 I)^-1, the minimiser of |J x - y|^2 + lam^2 |x|^2."""
    a = arm()
    pinv, jac = a.fn("pseudo_inverse", "q", "lam"), a.fn("jacobian_translational", "q")
    rng = np.random.default_rng(2522)
    for q, _ in random_states(3, seed=2523):
        lam, jt = rng.uniform(0.01, 0.5), jac(q)
        stacked = np.vstack([jt, lam * np.eye(3)])
        lstsq = np.linalg.lstsq(stacked, np.vstack([np.eye(2), np.zeros((3, 2))]), rcond=None)[0]
        assert_close("damped J+", pinv(q, lam), lstsq, atol=1e-10, rtol=1e-9, where=f"{at(q)}, lam = {lam:.3f}")


def _report_m_kin(q, l1, l2):
    return np.sqrt(l1**2 * l2**2 * np.sin(q[1]) ** 2)


def _lengths():
    return [float(link.length) for link in arm().robot.links]


def test_avoidance_potential_is_problem_2_5_5():
    """U = 1/2 k_s p^2 with p = 1/m_kin while m_kin < m_threshold, else 0 (eps = 0)."""
    a = arm()
    pot = a.fn("avoidance_potential_report", "q", "k_s", "m_threshold", "eps")
    l1, l2, _ = _lengths()
    rng = np.random.default_rng(255)
    active = 0
    for q, _ in random_states(3, seed=2551):
        q[1] = rng.uniform(-0.6, 0.6)  # half of the states inside the threshold
        k_s, m_th = rng.uniform(0.1, 5.0), 0.25 * l1 * l2
        m_kin = _report_m_kin(q, l1, l2)
        expected = 0.5 * k_s / m_kin**2 if m_kin < m_th else 0.0
        active += m_kin < m_th
        assert_close("U", pot(q, k_s, m_th, 0.0), expected, atol=1e-12, rtol=1e-12, where=at(q))
    assert 20 < active < N_STATES - 20, f"{active} of {N_STATES} states active: not a fair mix"


def _active_branch(entry):
    """The expression of the active branch of a Piecewise (or the entry itself)."""
    entry = sp.piecewise_fold(entry)
    return entry.args[0].expr if isinstance(entry, sp.Piecewise) else entry


def test_avoidance_torque_is_problem_2_5_6():
    """-dU/dq of the report's potential is [0, k_s cos q2 / (l1^2 l2^2 sin^3 q2), 0]
    inside the threshold: symbolically, hence for both signs of sin q2 (the report
    derives it for sin q2 > 0; its intermediate J_p is wrong for sin q2 < 0, erratum 10)."""
    m = _m3()
    g, q, p = m.gains, m.state.q, m.params
    tau = m["singularity_avoidance_report"].subs(g.eps, 0)
    l1, l2 = p.length[0], p.length[1]
    report = sp.Matrix([0, g.k_s * sp.cos(q[1]) / (l1**2 * l2**2 * sp.sin(q[1]) ** 3), 0])
    assert_trig_identity("active -dU/dq - report", tau.applyfunc(_active_branch), report, q)
    cond = sp.piecewise_fold(tau[1]).args[0].cond
    assert (
        isinstance(cond, sp.core.relational.StrictLessThan | sp.core.relational.StrictGreaterThan)
        and sp.expand(cond.lts - l1**2 * l2**2 * sp.sin(q[1]) ** 2) == 0
        and cond.gts == g.m_threshold**2
    ), f"active region is {cond}, expected m_kin^2 < m_threshold^2"


def test_avoidance_torque_matches_report_formula_numerically_where_sin_q2_positive():
    a = arm()
    tau = a.fn("singularity_avoidance_report", "q", "k_s", "m_threshold", "eps")
    l1, l2, _ = _lengths()
    rng = np.random.default_rng(256)
    for q, _ in random_states(3, seed=2561):
        q[1] = rng.uniform(0.02, 0.25)
        k_s = rng.uniform(0.1, 5.0)
        expected = [0.0, k_s * np.cos(q[1]) / (l1**2 * l2**2 * np.sin(q[1]) ** 3), 0.0]
        assert_close("tau_sing", tau(q, k_s, 0.25 * l1 * l2, 0.0), expected, atol=1e-9, rtol=1e-12, where=at(q))


def _numeric_gradient(f, q, h=1e-6):
    out = np.zeros_like(q)
    for i in range(q.size):
        e = np.zeros_like(q)
        e[i] = h
        out[i] = (f(q + e) - f(q - e)) / (2 * h)
    return out


@pytest.mark.parametrize("projector", ["static", "dynamic"])
def test_complete_control_is_problem_2_5_7_with_gravity_and_corrected_sign(projector):
    """tau = J^T (-K (x - x_d) - D x') + g - P D_null q' + P tau_sing (2.5.7 with the
    errata 8 and 9), rebuilt with numpy: P from np.linalg.pinv (static, as the report)
    or N = I - J^T (J M^-1 J^T)^-1 J M^-1 (dynamic, 2.5.1); tau_sing = -grad U by
    central differences of U = 1/2 k_s / det(J J^T) (exact manipulability)."""
    a = arm()
    key = "complete_control_static" if projector == "static" else "complete_control"
    law = a.fn(key, "q", "dq", "x_d", "K", "D", "D_null", "k_s", "m_threshold", "eps", "lam")
    jac, fk = a.fn("jacobian_translational", "q"), a.fn("fk", "q")
    mass, grav = a.fn("mass_matrix", "q"), a.fn("gravity_torque", "q")
    rng = np.random.default_rng(257 + (projector == "dynamic"))
    active = 0
    for q, dq in random_states(3, seed=2571):
        q[1:] = rng.uniform(-0.6, 0.6, 2)  # near the stretched singularity, about half active
        x_d, k_t, d_t = rng.uniform(-0.5, 0.5, 2), random_spd(rng, 2, 5, 80), random_spd(rng, 2, 1, 30)
        d_null, k_s, m_th = random_spd(rng, 3, 0.5, 10), rng.uniform(0.1, 2.0), 0.1

        def potential(qq):
            jq = jac(qq)
            m_sq = np.linalg.det(jq @ jq.T)
            return 0.5 * k_s / m_sq if np.sqrt(m_sq) < m_th else 0.0

        jt = jac(q)
        if projector == "static":
            proj = np.eye(3) - jt.T @ np.linalg.pinv(jt).T
        else:
            minv_jt = np.linalg.solve(mass(q), jt.T)
            proj = np.eye(3) - jt.T @ np.linalg.solve(jt @ minv_jt, minv_jt.T)
        tau_i = jt.T @ (-k_t @ (fk(q)[:2] - x_d) - d_t @ (jt @ dq)) + grav(q)
        tau_sing = -_numeric_gradient(potential, q)
        active += np.any(tau_sing != 0)
        expected = tau_i - proj @ d_null @ dq + proj @ tau_sing
        got = law(q, dq, x_d, k_t, d_t, d_null, k_s, m_th, 0.0, 0.0)
        assert_close(f"{key}", got, expected, atol=1e-6, rtol=1e-6, where=at(q, dq))
    assert 10 < active < N_STATES - 10, f"{active} of {N_STATES} states had active avoidance"


def test_complete_control_with_report_manipulability_is_problem_2_5_7_corrected():
    """The same law built from the report's m_kin torque [0, k_s cos q2 / (l1^2 l2^2 sin^3 q2), 0]
    and the static projector, against the report's formulas typed in numpy."""
    m, a = _m3(), arm()
    k = m.gains
    expr = control.complete_control(
        m["cartesian_impedance"],
        m["nullspace_projector_static"],
        k.d_null,
        m.state.dq,
        m["singularity_avoidance_report"],
    )
    law = a.expr_fn(expr, "q", "dq", "x_d", "K", "D", "D_null", "k_s", "m_threshold", "eps", "lam")
    jac, fk, grav = a.fn("jacobian_translational", "q"), a.fn("fk", "q"), a.fn("gravity_torque", "q")
    l1, l2, _ = _lengths()
    rng = np.random.default_rng(2572)
    for q, dq in random_states(3, seed=2573):
        q[1] = rng.uniform(-0.6, 0.6)
        x_d, k_t, d_t = rng.uniform(-0.5, 0.5, 2), random_spd(rng, 2, 5, 80), random_spd(rng, 2, 1, 30)
        d_null, k_s, m_th = random_spd(rng, 3, 0.5, 10), rng.uniform(0.1, 2.0), 0.25 * l1 * l2
        jt = jac(q)
        proj = np.eye(3) - jt.T @ np.linalg.pinv(jt).T
        tau2 = k_s * np.cos(q[1]) / (l1**2 * l2**2 * np.sin(q[1]) ** 3) if _report_m_kin(q, l1, l2) < m_th else 0.0
        expected = (
            jt.T @ (-k_t @ (fk(q)[:2] - x_d) - d_t @ (jt @ dq))
            + grav(q)
            - proj @ d_null @ dq
            + proj @ np.array([0.0, tau2, 0.0])
        )
        got = law(q, dq, x_d, k_t, d_t, d_null, k_s, m_th, 0.0, 0.0)
        assert_close("complete law (report m_kin)", got, expected, atol=1e-8, rtol=1e-9, where=at(q, dq))
