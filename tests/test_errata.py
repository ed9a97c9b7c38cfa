"""Every erratum of docs/errata.md: the report's version and the correct one.

Erratum 1 (Task 7 typo) lives in test_report_numbers.py with the other
printed numbers; each erratum k has at least one test named test_erratum_k_*
(checked at the end of this file).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import scipy.linalg
import sympy as sp
import yaml
from derive_helpers import (
    N_STATES,
    PRINTED_DET_UNREACHABLE,
    PRINTED_J_UNREACHABLE,
    ROOT,
    TASK8_Q0_DEG,
    arm,
    assert_close,
    assert_trig_identity,
    at,
    joint_angles_from_pose_jacobian,
    model,
    random_spd,
    random_states,
    settle_impedance,
    simulate_observer,
    trig_normal_form,
)
from sim_helpers import numpy_module, run, scenario_data

from derive import observer
from derive.gain_design import damping_sqrt_design, damping_symmetric_design


def _lengths():
    return [float(link.length) for link in arm().robot.links]


def _report_tau2(q2, k_s, l1, l2, regularisation=0.0):
    """tau2 of Problem 2.5.6 / Task 17 as printed (Task 17 adds 1e-6 to the denominator)."""
    return k_s * np.cos(q2) / (l1**2 * l2**2 * np.sin(q2) ** 3 + regularisation)


# ------------------------------------------------------------------ 2: Task 8 det


def test_erratum_2_printed_unreachable_matrix_has_det_l1_l2_sin_q2_not_minus_0_0153():
    """det(printed J) = -0.0786 = l1 l2 sin(-45 deg); the report states -0.0153. The
    matrix is the model's J at q = [-90, -45, -60] deg, recovered from its entries."""
    l1, l2, _ = _lengths()
    det = np.linalg.det(np.array(PRINTED_J_UNREACHABLE))
    assert round(det, 4) == -0.0786, f"det(printed J) = {det:.6f}"
    assert abs(det - l1 * l2 * np.sin(np.deg2rad(-45.0))) < 2e-4
    assert abs(det - PRINTED_DET_UNREACHABLE) > 0.06, f"det {det:.4f} vs the stated {PRINTED_DET_UNREACHABLE}"
    q, _ = joint_angles_from_pose_jacobian(PRINTED_J_UNREACHABLE, _lengths())
    q_wrapped = np.rad2deg(np.angle(np.exp(1j * q)))
    assert_close("q of the printed matrix (deg)", q_wrapped, [-90.0, -45.0, -60.0], atol=0.02)
    assert_close("model J at that q", arm().fn("jacobian", "q")(q), PRINTED_J_UNREACHABLE, atol=1e-4)


def test_erratum_2_printed_unreachable_matrix_is_not_a_rest_state():
    """Its TCP is at (-0.558, -0.483), 2.06 m from the target [0, 1.5], where the
    spring torque J^T K (x_d - x) is tens of N m: at rest the arm would accelerate."""
    a = arm()
    q, _ = joint_angles_from_pose_jacobian(PRINTED_J_UNREACHABLE, _lengths())
    tcp = a.fn("fk", "q")(q)[:2]
    assert_close("TCP of the printed matrix", tcp, [-0.5577, -0.4828], atol=2e-4)
    distance = np.linalg.norm(tcp - [0.0, 1.5])
    assert 2.05 < distance < 2.07, f"distance to the target {distance:.4f} m"
    spring = a.fn("jacobian_translational", "q")(q).T @ (40.0 * (np.array([0.0, 1.5]) - tcp))
    assert np.max(np.abs(spring)) > 10.0, f"spring torque {spring} N m"
    assert np.max(np.abs(spring - a.fn("gravity_torque", "q")(q))) > 10.0  # nor at rest without + g


def test_erratum_2_unreachable_target_rests_in_the_singular_stretched_posture():
    """From the Task 8 start the compensated law stretches the arm toward [0, 1.5]:
    it rests at q = [90, 0, 0] deg (mod 360), TCP (0, 1), where det J = 0. The rest
    state is singular, not 'near-singular' as the report reasons."""
    a = arm()
    rest, speed = settle_impedance(a, np.deg2rad(TASK8_Q0_DEG), [0.0, 1.5])
    assert speed < 1e-6, f"not at rest: |dq| = {speed:.3g}"
    assert_close("rest q (deg, wrapped)", np.rad2deg(np.angle(np.exp(1j * rest))), [90.0, 0.0, 0.0], atol=1e-6)
    assert_close("TCP at rest", a.fn("fk", "q")(rest)[:2], [0.0, 1.0], atol=1e-9)
    det = np.linalg.det(a.fn("jacobian", "q")(rest))
    assert abs(det) < 1e-9, f"det J at rest = {det:.3g}"


# ------------------------------------------------------------------ 3: observer C vs C^T


def test_erratum_3_report_observer_error_is_driven_by_c_transpose_minus_c():
    """With the report's C q' the estimator obeys tau_hat' = K_I (tau_ext - tau_hat +
    (C^T - C) q') (symbolic), and (C^T - C) q' is not zero when the arm moves."""
    m, a = model(3), arm()
    k_i, c, dq = m.gains.k_i, m["coriolis_matrix"], m.state.dq
    rate = observer.observer_rate(k_i, m["momentum_rate"], m["observer_integrand_report"])
    expected = k_i * (m.tau_ext - m.tau_hat + (c.T - c) * dq)
    assert (rate - expected).applyfunc(sp.expand) == sp.zeros(3, 1)
    cor = a.fn("coriolis_matrix", "q", "dq")
    largest = max(np.max(np.abs((cor(q, v).T - cor(q, v)) @ v)) for q, v in random_states(3, seed=31))
    assert largest > 1.0, f"max |(C^T - C) dq| over {N_STATES} states is only {largest:.3g} N m"


def test_erratum_3_report_observer_shows_a_phantom_torque_without_contact():
    """Same simulated motion, no external torque: the C^T observer stays within its
    O(dt) error, the report's C observer reports several N m."""
    ours = np.max(np.abs(simulate_observer(arm(), 1e-3, 1.5, np.zeros(3))[1]))
    report = np.max(np.abs(simulate_observer(arm(), 1e-3, 1.5, np.zeros(3), report_coriolis=True)[1]))
    assert ours < 0.05, f"C^T observer: max |tau_hat| = {ours:.4f} N m without contact"
    assert report > 1.0, f"report's C observer: max |tau_hat| = {report:.4f} N m"


# ------------------------------------------------------------------ 4: manipulability


def test_erratum_4_exact_manipulability_is_the_cauchy_binet_sum_not_l1_l2_sin_q2():
    m = model(3)
    q, p = m.state.q, m.params
    l1, l2, l3 = p.length
    s2, s3, s23 = sp.sin(q[1]), sp.sin(q[2]), sp.sin(q[1] + q[2])
    cauchy_binet = (l1 * l2 * s2 + l1 * l3 * s23) ** 2 + (l1 * l3 * s23 + l2 * l3 * s3) ** 2 + (l2 * l3 * s3) ** 2
    jt = m["jacobian_translational"]
    assert_trig_identity("det(J J^T) - SPEC's Cauchy-Binet sum", (jt * jt.T).det(), cauchy_binet, q)
    assert_trig_identity("manipulability_squared - Cauchy-Binet", m["manipulability_squared"], cauchy_binet, q)
    rest = trig_normal_form((jt * jt.T).det() - m["manipulability_report_squared"], q)
    assert rest != 0, "the report's closed form should not be the 3-link manipulability"


def test_erratum_4_report_closed_form_is_the_two_link_manipulability():
    m = model(2)
    assert_trig_identity(
        "det(J J^T) of a 2-link arm - l1^2 l2^2 sin^2 q2",
        m["manipulability_squared"],
        m["manipulability_report_squared"],
        m.state.q,
    )


def test_erratum_4_report_measure_flags_a_regular_posture_as_singular():
    """At q2 = 0, q3 = 90 deg the report's m_kin is 0, but J has rank 2 (m = sqrt(6)/9).
    Near it (q2 = 0.01) singularity_avoidance_report (m_kin) pushes hard while
    singularity_avoidance (exact m) is inactive, both with the 25 % threshold."""
    a = arm()
    q = np.array([0.3, 0.0, np.pi / 2])
    assert a.fn("manipulability_report", "q")(q) < 1e-15
    assert_close("exact m", a.fn("manipulability", "q")(q), np.sqrt(6) / 9, atol=1e-14)
    assert np.linalg.svd(a.fn("jacobian_translational", "q")(q), compute_uv=False)[-1] > 0.1
    l1, l2, _ = _lengths()
    near = (np.array([0.3, 0.01, np.pi / 2]), 1.0, 0.25 * l1 * l2, 0.0)
    exact = a.fn("singularity_avoidance", "q", "k_s", "m_threshold", "eps")(*near)
    report = a.fn("singularity_avoidance_report", "q", "k_s", "m_threshold", "eps")(*near)
    assert np.all(exact == 0), f"exact-m torque {exact}"
    assert report[1] > 1e5, f"report-m torque {report}"


# ------------------------------------------------------------------ 5: Task 17 regularisation


def test_erratum_5_report_regularised_torque_has_a_pole_for_negative_sin_q2():
    """k_s cos q2 / (l1^2 l2^2 sin^3 q2 + 1e-6) divides by zero at
    q2* = -asin((1e-6 / (l1^2 l2^2))^(1/3)) = -0.0433 rad, inside the active region."""
    l1, l2, _ = _lengths()
    q_pole = -np.arcsin((1e-6 / (l1**2 * l2**2)) ** (1 / 3))
    assert -0.044 < q_pole < -0.043
    assert l1 * l2 * abs(np.sin(q_pole)) < 0.25 * l1 * l2, "the pole is inside the 25 % threshold"
    below, above = (_report_tau2(q_pole + d, 1.0, l1, l2, 1e-6) for d in (-1e-9, 1e-9))
    assert abs(below) > 1e6 and abs(above) > 1e6 and np.sign(below) != np.sign(above), (
        f"report torque at q2* -+ 1e-9: {below:.3g}, {above:.3g}"
    )


def test_erratum_5_regularised_potential_torque_is_finite_for_both_signs():
    """tau2 = k_s l1^2 l2^2 s c / (l1^2 l2^2 s^2 + eps)^2 from U = 1/2 k_s / (m_kin^2 + eps):
    on a fine q2 grid through q2* and 0 it stays below its analytic maximum
    9 k_s sqrt(l1^2 l2^2 eps / 3) / (16 eps^2), and is odd in q2."""
    a = arm()
    tau = a.fn("singularity_avoidance_report", "q", "k_s", "m_threshold", "eps")
    l1, l2, _ = _lengths()
    k_s, eps, m_th = 1.0, 1e-6, 0.25 * l1 * l2
    bound = 9 * k_s * np.sqrt(l1**2 * l2**2 * eps / 3) / (16 * eps**2)
    grid = np.concatenate([np.linspace(-0.3, 0.3, 6001), [-np.arcsin((1e-6 / (l1**2 * l2**2)) ** (1 / 3)), 0.0]])
    for q2 in grid:
        value = tau(np.array([0.4, q2, -0.2]), k_s, m_th, eps)
        assert np.all(np.isfinite(value)) and abs(value[1]) <= bound * (1 + 1e-9), (
            f"tau2 at q2 = {q2:.5f}: {value[1]:.6g} (bound {bound:.6g})"
        )
        mirrored = tau(np.array([0.4, -q2, -0.2]), k_s, m_th, eps)
        assert abs(value[1] + mirrored[1]) <= 1e-9 * max(1.0, abs(value[1])), f"not odd at q2 = {q2}"


# ------------------------------------------------------------------ 6: projectors, vector form


def test_erratum_6_static_projector_torque_moves_the_tcp_dynamic_does_not():
    """J M^-1 (I - J^T J+^T) != 0: torques projected by the static projector accelerate
    the TCP; N of Problem 2.5.1 gives J M^-1 N = 0 (also test_dynamic_projector_...)."""
    a = arm()
    static, dyn = a.fn("nullspace_projector_static", "q", "lam"), a.fn("nullspace_projector", "q", "lam")
    jac, mass = a.fn("jacobian_translational", "q"), a.fn("mass_matrix", "q")
    smallest_static = np.inf
    for q, _ in random_states(3, seed=61):
        jt, minv = jac(q), np.linalg.inv(mass(q))
        leak = np.max(np.abs(jt @ minv @ static(q, 0.0)))
        smallest_static = min(smallest_static, leak)
        assert_close("J M^-1 N (dynamic)", jt @ minv @ dyn(q, 0.0), np.zeros((2, 3)), atol=1e-10, where=at(q))
    assert smallest_static > 1e-3, f"J M^-1 N_static almost vanished ({smallest_static:.3g}) at some state"


def test_erratum_6_report_tau_null_is_a_matrix_the_torque_is_a_vector():
    """(I - J^T J+^T) times the scalar of 2.5.6 is 3 x 3; the torque is P [0, tau2, 0]^T."""
    m = model(3)
    k, q, p = m.gains, m.state.q, m.params
    tau2 = k.k_s * sp.cos(q[1]) / (p.length[0] ** 2 * p.length[1] ** 2 * sp.sin(q[1]) ** 3)
    as_printed = m["nullspace_projector_static"] * tau2
    assert as_printed.shape == (3, 3), "the printed expression is not a matrix?"

    def active(entry):
        entry = sp.piecewise_fold(entry)
        return entry.args[0].expr if isinstance(entry, sp.Piecewise) else entry

    vector = m["singularity_avoidance_report"].subs(k.eps, 0).applyfunc(active)
    assert vector.shape == (3, 1)
    assert_trig_identity("derived torque - [0, tau2, 0]", vector, sp.Matrix([0, tau2, 0]), q)


# ------------------------------------------------------------------ 7: square-root damping symmetry


def _design_states(count, seed):
    rng = np.random.default_rng(seed)
    mass = arm().fn("mass_matrix", "q")
    for q, _ in random_states(3, count=count, seed=seed + 1):
        yield q, mass(q), random_spd(rng, 3, 0.5, 200.0), rng.uniform(0.05, 2.5)


def test_erratum_7_literal_sqrt_design_is_symmetric_for_every_spd_kp():
    """2 zeta M sqrt(M^-1 K_p) (principal root, scipy.linalg.sqrtm of the non-symmetric
    product) is symmetric to 1e-10 for random SPD K_p and equals
    2 zeta M^1/2 (M^-1/2 K_p M^-1/2)^1/2 M^1/2: the claim of docs/errata.md erratum 7 does not hold."""
    for q, m0, k_p, zeta in _design_states(N_STATES, 71):
        k_d = damping_sqrt_design(m0, k_p, zeta)
        scale = np.max(np.abs(k_d))
        assert_close("K_d - K_d^T (relative)", (k_d - k_d.T) / scale, np.zeros((3, 3)), atol=1e-10, where=at(q))
        assert_close(
            "literal vs symmetric design (relative)",
            k_d / scale,
            damping_symmetric_design(m0, k_p, zeta) / scale,
            atol=1e-10,
            where=at(q),
        )
        assert np.linalg.eigvalsh((k_d + k_d.T) / 2)[0] > 0, f"K_d not positive definite{at(q)}"


def test_erratum_7_every_mode_of_the_design_has_damping_ratio_zeta():
    """M0 q'' + K_d q' + K_p q = 0: with omega_i^2 the generalised eigenvalues of
    (K_p, M0), the roots are omega_i (-zeta +- sqrt(zeta^2 - 1)), i.e. every mode has
    damping ratio zeta. Checked two ways: the eigenvalues of the first-order system
    matrix, and det(lambda^2 M0 + lambda K_d + K_p) = 0 at each predicted root."""
    for q, m0, k_p, _ in _design_states(40, 72):
        for zeta in (0.2, 0.7, 1.0, 1.8):
            k_d = damping_sqrt_design(m0, k_p, zeta)
            omega = np.sqrt(scipy.linalg.eigh(k_p, m0, eigvals_only=True))
            root = np.sqrt(complex(zeta**2 - 1))
            predicted = np.concatenate([omega * (-zeta + root), omega * (-zeta - root)])
            system = np.block([[np.zeros((3, 3)), np.eye(3)], [-np.linalg.solve(m0, k_p), -np.linalg.solve(m0, k_d)]])
            eig = np.linalg.eigvals(system)
            key = lambda z: (round(z.real, 4), round(z.imag, 4))  # noqa: E731
            # zeta = 1 gives double roots (defective): eigvals is then only sqrt(eps) accurate
            tol = 1e-5 if zeta == 1.0 else 1e-8
            assert_close(
                f"roots (zeta = {zeta}), real",
                np.array(sorted(eig, key=key)).real,
                np.array(sorted(predicted, key=key)).real,
                atol=tol * omega.max(),
                where=at(q),
            )
            assert_close(
                f"roots (zeta = {zeta}), imag",
                np.array(sorted(eig, key=key)).imag,
                np.array(sorted(predicted, key=key)).imag,
                atol=tol * omega.max(),
                where=at(q),
            )
            for lam in predicted:
                pencil = lam**2 * m0 + lam * k_d + k_p
                s = np.linalg.svd(pencil, compute_uv=False)
                assert s[-1] <= 1e-10 * s[0], f"det(pencil) != 0 at predicted root {lam}{at(q)}"


def test_erratum_7_wrong_side_products_are_what_is_not_symmetric():
    """The failure the erratum describes (non-symmetric for general K_p, symmetric for
    K_p = k I) is that of 2 zeta sqrt(M^-1 K_p) M (factors swapped) and of
    2 zeta sqrt(M K_p), not of the report's formula."""
    for q, m0, k_p, zeta in _design_states(20, 73):
        for name, design in (
            ("sqrt(M^-1 K_p) M", lambda kp: scipy.linalg.sqrtm(np.linalg.solve(m0, kp)).real @ m0),
            ("sqrt(M K_p)", lambda kp: scipy.linalg.sqrtm(m0 @ kp).real),
        ):
            general, scalar = 2 * zeta * design(k_p), 2 * zeta * design(7.0 * np.eye(3))
            asym = np.max(np.abs(general - general.T)) / np.max(np.abs(general))
            assert asym > 1e-3, f"{name} is symmetric ({asym:.2g}) for a general K_p{at(q)}"
            assert_close(f"{name} - transpose, K_p = 7 I", scalar, scalar.T, atol=1e-10 * np.max(np.abs(scalar)))


# ------------------------------------------------------------------ 8: sign of tau_null


def test_erratum_8_report_sign_pushes_toward_the_singularity():
    """Inside the threshold, both signs of sin q2: with 2.5.7's minus sign,
    tau_null = -P [0, tau2, 0] has tau . grad U > 0 and a small step along it raises U
    (toward q2 = 0); the derived +P tau_sing has tau . grad U < 0 and lowers U.
    P is the static projector 2.5.7 uses; grad U by central differences."""
    a = arm()
    pot = a.fn("avoidance_potential_report", "q", "k_s", "m_threshold", "eps")
    static = a.fn("nullspace_projector_static", "q", "lam")
    tau_sing = a.fn("singularity_avoidance_report", "q", "k_s", "m_threshold", "eps")
    l1, l2, _ = _lengths()
    k_s, m_th = 0.5, 0.25 * l1 * l2
    rng = np.random.default_rng(81)
    for q, _ in random_states(3, seed=82):
        q[1] = rng.choice([-1, 1]) * rng.uniform(0.03, 0.2)
        u = lambda x: pot(x, k_s, m_th, 0.0)  # noqa: E731
        grad = np.array([(u(q + h) - u(q - h)) / 2e-7 for h in 1e-7 * np.eye(3)])
        proj = static(q, 0.0)
        report = -proj @ np.array([0.0, _report_tau2(q[1], k_s, l1, l2), 0.0])
        derived = proj @ tau_sing(q, k_s, m_th, 0.0)
        assert report @ grad > 0, f"report tau_null . grad U = {report @ grad:.4g}{at(q)}"
        assert derived @ grad < 0, f"derived tau_null . grad U = {derived @ grad:.4g}{at(q)}"
        step = 1e-6 / np.linalg.norm(report)
        assert u(q + step * report) > u(q) > u(q + step * derived), f"U along the torques{at(q)}"


# ------------------------------------------------------------------ 9: missing gravity compensation


def _target_postures(x_d, count=3601):
    """Postures of arm3 with the TCP exactly on x_d: phi sampled, both elbows."""
    l1, l2, l3 = _lengths()
    for phi in np.linspace(-np.pi, np.pi, count):
        wrist = np.asarray(x_d) - l3 * np.array([np.cos(phi), np.sin(phi)])
        c2 = (wrist @ wrist - l1**2 - l2**2) / (2 * l1 * l2)
        if abs(c2) > 1:
            continue
        for elbow in (1.0, -1.0):
            q2 = elbow * np.arccos(c2)
            q1 = np.arctan2(wrist[1], wrist[0]) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
            yield np.array([q1, q2, phi - q1 - q2])


def test_erratum_9_holding_any_posture_on_the_task8_target_needs_a_spring_stretch_over_1_cm():
    """Without + g, rest at q needs J^T F = g(q) from the spring F = -K (x - x_d). At
    every posture with the TCP on [0, 0.5] (phi every 0.1 deg, both elbows) that force
    is |J+^T g| >= 27 N, a stretch |K^-1 J+^T g| >= 0.69 m at K = 40 I (linearised).
    So the uncompensated 2.3.4 / 2.5.7 law cannot rest within 1 cm of the target."""
    a = arm()
    jac, fk, grav = a.fn("jacobian_translational", "q"), a.fn("fk", "q"), a.fn("gravity_torque", "q")
    stretches = []
    for q in _target_postures([0.0, 0.5]):
        assert_close("TCP", fk(q)[:2], [0.0, 0.5], atol=1e-12, where=at(q))
        stretches.append(np.linalg.norm(np.linalg.pinv(jac(q)).T @ grav(q)) / 40.0)
    assert len(stretches) > 3000, f"only {len(stretches)} postures sampled"
    assert min(stretches) > 0.01, f"smallest stretch {min(stretches):.4f} m"
    assert min(stretches) > 0.65, f"smallest stretch {min(stretches):.4f} m (0.69 m expected)"


def test_erratum_9_uncompensated_task8_run_rests_far_from_the_target():
    """Simulated from the Task 8 start with the plant friction, the law without + g
    comes to rest 0.83 m from [0, 0.5] (folded, TCP at (0, -1/3)); with + g it rests
    on the target (test_task8_reachable_rest_posture_and_its_det_are_not_unique)."""
    a = arm()
    rest, speed = settle_impedance(a, np.deg2rad(TASK8_Q0_DEG), [0.0, 0.5], gravity_compensation=False)
    assert speed < 1e-6, f"not at rest: |dq| = {speed:.3g}"
    miss = np.linalg.norm(a.fn("fk", "q")(rest)[:2] - [0.0, 0.5])
    assert miss > 0.01, f"rests {miss:.4f} m from the target"
    assert abs(miss - 5 / 6) < 1e-6, f"rests {miss:.6f} m from the target, expected 5/6 m"


# ------------------------------------------------------------------ 10: J_p of 2.5.6


def test_erratum_10_report_jp_has_the_wrong_sign_for_negative_sin_q2():
    """p = 1/m_kin = 1/(l1 l2 |sin q2|): dp/dq2 = -cos q2 sgn(sin q2) / (l1 l2 sin^2 q2).
    The report's J_p = -cos q2 / (l1 l2 sin^2 q2) holds for sin q2 > 0 only; the final
    torque k_s cos q2 / (l1^2 l2^2 sin^3 q2) is right for both signs (two slips cancel)."""
    a = arm()
    m_kin = a.fn("manipulability_report", "q")
    l1, l2, _ = _lengths()
    for q2 in (0.3, 1.2, 2.5, -0.3, -1.2, -2.5):
        q = np.array([0.2, q2, -0.4])
        h = 1e-7
        dp = (1 / m_kin(q + [0, h, 0]) - 1 / m_kin(q - [0, h, 0])) / (2 * h)
        report_jp = -np.cos(q2) / (l1 * l2 * np.sin(q2) ** 2)
        if np.sin(q2) > 0:
            assert_close(f"dp/dq2 at q2 = {q2}", dp, report_jp, atol=1e-5, rtol=1e-6)
        else:
            assert_close(f"dp/dq2 at q2 = {q2}", dp, -report_jp, atol=1e-5, rtol=1e-6)


# ------------------------------------------------------------------ 11: 2.4.2 acceleration


def test_erratum_11_effective_torque_needs_the_acceleration_not_the_velocity():
    """2.4.2 writes tau_e = M(q) q' + C q' + g; along the dynamics M q'' + C q' + g = tau
    holds and the printed M q' form misses by more than 1 N m at most states."""
    a = arm()
    fd, mass = a.fn("forward_dynamics", "q", "dq", "tau"), a.fn("mass_matrix", "q")
    cor, grav = a.fn("coriolis_matrix", "q", "dq"), a.fn("gravity_torque", "q")
    rng, misses = np.random.default_rng(111), 0
    for q, dq in random_states(3, seed=112):
        tau = rng.uniform(-20, 20, 3)
        ddq = fd(q, dq, tau)
        assert_close("M ddq + C dq + g", mass(q) @ ddq + cor(q, dq) @ dq + grav(q), tau, atol=1e-9, where=at(q, dq))
        misses += np.max(np.abs(mass(q) @ dq + cor(q, dq) @ dq + grav(q) - tau)) > 1.0
    assert misses > N_STATES * 0.9, f"the printed form missed at only {misses} of {N_STATES} states"


REPORT_TEXT = ROOT / "docs" / "report" / "report.md"  # a copy of the report (docs/report/README.md)


def test_erratum_11_the_conversion_mangles_q_dot_elsewhere_in_the_report():
    """The report's text shows the conversion that may have turned q'' into q' in 2.4.2: Task 11's noise
    sentence writes q' as 'q_d ot', Problem 2.2.1's law writes \\boldsymbol{\\tau} as 'oldsymbol{ au}',
    and 2.4.2's formulas print \\dot{\\mathbf{q}}_n after M(q_n) (no \\ddot). Fails if the report text no
    longer shows these (then erratum 11's remark on its origin is to be dropped)."""
    text = REPORT_TEXT.read_text(encoding="utf-8")
    assert "for $q_d ot \\ 1 \\times 10^{-7}$" in text
    assert "$$oldsymbol{ au} = -\\mathbf{K}_p" in text and "\\boldsymbol{\\tau}" in text
    section = text[text.rindex("2.4.2 Problem 2") : text.rindex("2.4.3 Problem 3")]  # the body, not the contents
    assert section.count("\\mathbf{M}(\\mathbf{q}_n)\\dot{\\mathbf{q}}_n") == 1
    assert section.count("\\mathbf{M}(\\mathbf{q}_d)\\dot{\\mathbf{q}}_d") == 1 and "\\ddot" not in section


# ------------------------------------------------------------------ 14: 2.4.2 swapped disadvantages


def _effective_torque_errors(noise):
    """Errors (rms of |error|, peak; N m) of the two 2.4.2 estimates of tau_e against the true tau + tau_ext
    on Task 5's well-damped run, with `noise` (a scenario noise block) or none: from measurements,
    M(q_m) q''_m + C(q_m, q'_m) q'_m + g(q_m) with q''_m the forward difference of the measured q'; from the
    desired (regulation) trajectory, g(q_d). Model terms from the generated numpy module (not the C loop)."""
    r = run("task05_pd_well_damped", noise=noise) if noise else run("task05_pd_well_damped")
    tr, dt, m = r.trajectory, r.scenario.dt, numpy_module()
    ddq = np.diff(tr.dq_meas, axis=0) / dt
    q, dq = tr.q_meas[:-1], tr.dq_meas[:-1]
    true = (tr.tau + tr.tau_ext)[:-1]
    meas = np.einsum("nij,nj->ni", m.mass_matrix(q), ddq) + m.coriolis_torque(q, dq) + m.gravity_torque(q)
    desired = m.gravity_torque(r.gains.q_d[None, :])
    out = {}
    for name, est in (("measurements", meas), ("desired", desired)):
        err = est - true
        out[name] = (float(np.sqrt(np.mean(np.sum(err**2, axis=1)))), float(np.abs(err).max()))
    return out


def test_erratum_14_measurement_estimate_is_the_noisy_one_desired_ignores_the_tracking():
    """Without noise the measurement-based tau_e is exact to the finite difference (0.0042 N m rms), the
    desired-trajectory one misses by the whole transient (29.3 N m rms, peak 618); Task 11's noise makes the
    measurement-based error ~450x larger (1.9 N m rms, peak 107) and barely moves the desired one (29.4).
    The report says the opposite (the desired one "relies on the noisy acceleration"); fails if the
    measurement-based estimate is not the noise-sensitive one, or the numbers of docs/errata.md drift."""
    clean = _effective_torque_errors(None)
    noisy = _effective_torque_errors(scenario_data("task11_observer_noise")["noise"])
    assert noisy["measurements"][0] > 100 * clean["measurements"][0], (clean, noisy)
    assert abs(noisy["desired"][0] / clean["desired"][0] - 1) < 0.05, (clean, noisy)
    assert clean["desired"][0] > 1000 * clean["measurements"][0], clean
    doc = {
        "clean measurements": (f"{clean['measurements'][0]:.2g}", f"{clean['measurements'][1]:.2g}"),
        "noisy measurements": (f"{noisy['measurements'][0]:.2g}", f"{noisy['measurements'][1]:.3g}"),
        "clean desired": (f"{clean['desired'][0]:.3g}", f"{clean['desired'][1]:.3g}"),
        "noisy desired": (f"{noisy['desired'][0]:.3g}", f"{noisy['desired'][1]:.3g}"),
    }
    assert doc == {
        "clean measurements": ("0.0042", "0.63"),
        "noisy measurements": ("1.9", "107"),
        "clean desired": ("29.3", "618"),
        "noisy desired": ("29.4", "623"),
    }, doc
    entry = (ROOT / "docs" / "errata.md").read_text(encoding="utf-8").split("## 14.")[1].split("## 15.")[0]
    for rms, peak in doc.values():
        assert f"{rms} (peak {peak})" in entry, (rms, peak)


# ------------------------------------------------------------------ 15: 2.5.5 threshold


def test_erratum_15_report_threshold_is_9_5_percent_of_the_true_maximum():
    """The exact manipulability sqrt(det(Jt Jt^T)) of arm3 peaks at 0.2927 m^2 (optimised over q2, q3 from
    the best point of a 2-degree grid; q1 does not enter), at |q2| = 44.7, |q3| = 64.9 deg with equal signs;
    0.25 l1 l2 = 1/36 is 9.5 % of it, and 25 % of it is the exact-measure Task 17 threshold 0.0732. Fails if
    the maximum, the posture or the exact-measure scenarios' threshold differ from the entry."""
    import scipy.optimize

    m = arm().fn("manipulability", "q")
    l1, l2, _ = _lengths()
    axis = np.radians(np.arange(-180.0, 180.0, 2.0))
    grid = [(a, b) for a in axis for b in axis]
    best = max(grid, key=lambda p: m(np.array([0.0, *p])))
    res = scipy.optimize.minimize(
        lambda p: -m(np.array([0.0, *p])), best, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-13}
    )
    m_max = -res.fun
    assert round(m_max, 4) == 0.2927, m_max
    assert abs(m(np.array([1.234, *res.x])) - m_max) < 1e-12  # independent of q1
    q23 = np.degrees(np.abs(res.x))
    assert np.allclose(q23, [44.7, 64.9], atol=0.05) and np.sign(res.x[0]) == np.sign(res.x[1]), res.x
    assert round(100 * 0.25 * l1 * l2 / m_max, 1) == 9.5
    exact = yaml.safe_load((ROOT / "sim" / "scenarios" / "task17_exact_measure_with_avoidance.yaml").read_text())
    assert round(exact["controller"]["m_threshold"], 4) == round(0.25 * m_max, 4) == 0.0732


# ------------------------------------------------------------------ bookkeeping


def test_every_erratum_in_the_doc_has_a_test():
    doc = (ROOT / "docs" / "errata.md").read_text()
    numbers = {int(n) for n in re.findall(r"^## (\d+)\.", doc, flags=re.M)}
    assert numbers == set(range(1, max(numbers) + 1)), f"errata numbered {sorted(numbers)}"
    sources = "".join(p.read_text() for p in Path(__file__).parent.glob("test_*.py"))
    missing = [n for n in sorted(numbers) if not re.search(rf"def test_erratum_{n}_", sources)]
    assert not missing, f"errata without a test_erratum_<n>_ test: {missing}"


# Files that still cite the numbering of SPEC.md, a file the repository does not hold, and why.
# Each must still hold such a citation (a fixed file leaves this list, or the test fails).
SPEC_CITATIONS_PENDING: dict[str, str] = {}
CITING = ("armgen", "benchmarks", "derive", "docs", "firmware", "robots", "sim", "templates", "tests")
CITED = re.compile(r"\berrat(?:um|a) (\d+(?:(?:, | and | ?[-–] ?)\d+)*)", re.I)


def test_every_erratum_citation_names_an_entry_of_docs_errata_md():
    """Each "erratum N" / "errata N and M" in the hand-written code and docs is an entry of docs/errata.md,
    and none cites SPEC.md's numbering outside SPEC_CITATIONS_PENDING; fails naming the file and the citation."""
    doc = (ROOT / "docs" / "errata.md").read_text(encoding="utf-8")
    numbers = {int(n) for n in re.findall(r"^## (\d+)\.", doc, flags=re.M)}
    files = [ROOT / "README.md"] + [
        p
        for top in CITING
        for p in sorted((ROOT / top).rglob("*"))
        if p.suffix in (".py", ".md", ".yaml", ".j2", ".c", ".h") and p.is_file()
    ]
    unknown, spec = [], set()
    for path in files:
        rel = path.relative_to(ROOT).as_posix()
        text = path.read_text(encoding="utf-8")
        unknown += [
            f"{rel}: {m.group(0)}"
            for m in CITED.finditer(text)
            if not set(map(int, re.findall(r"\d+", m.group(1)))) <= numbers
        ]
        if rel != "docs/errata.md" and re.search(r"SPEC(?:\.md)?,? errat", text):
            spec.add(rel)
    assert not unknown, f"citations of errata docs/errata.md does not hold: {unknown}"
    assert spec == set(SPEC_CITATIONS_PENDING), (
        f"cite 'docs/errata.md erratum N' instead: {sorted(spec - set(SPEC_CITATIONS_PENDING))}; "
        f"no longer citing SPEC (drop from SPEC_CITATIONS_PENDING): {sorted(set(SPEC_CITATIONS_PENDING) - spec)}"
    )
