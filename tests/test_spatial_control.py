"""The report's concepts on spatial arms (issue 14, "Functions" and "Proof"): manipulability and its
gradient, the damped pseudo-inverse, both nullspace projectors, the pose error, every control law and the
momentum observer of a URDF arm, on the numpy target and the double C build.

The oracle is numpy linear algebra (det, solve, finite differences) over the generated model terms that
tests/test_spatial_dynamics.py proves against Pinocchio (J, M, C, g, the pose): so each law is checked
against its own definition, computed by a different route than the generated straight-line program
(Cauchy-Binet minors, unrolled LDL^T). And the laws are checked by what they are for: the
operational-space law makes the task follow its reference dynamics whatever the nullspace term does, the
observer recovers a constant external torque.

Arms: the Panda (7 joints, redundant: a 1-dimensional self-motion), the UR5 (6), both from the session's
spatial_bank. States: the arm's seeded states (spatial_helpers.sample_states); where an identity holds only
off singularities, the states whose Jacobian has smallest singular value > SIGMA_MIN.
"""

from __future__ import annotations

import numpy as np
import pytest
import spatial_helpers as sh

ARMS = ("panda", "ur5")
SIGMA_MIN = 0.05  # smallest singular value of J for the "regular" states
TOL = 1e-10  # relative to max(1, |value|): the oracle's own rounding grows with cond(J), cond(M)
FD_STEP = 1e-6


@pytest.fixture(scope="module", params=ARMS)
def key(request) -> str:
    return request.param


@pytest.fixture
def arm(spatial_bank, key) -> sh.Arm:
    return spatial_bank.arm(key)


def _regular(arm) -> np.ndarray:
    """Indices of the states whose 6 x n Jacobian has smallest singular value > SIGMA_MIN."""
    sigma = np.linalg.svd(arm.numpy.jacobian(arm.states["q"]), compute_uv=False)[:, -1]
    idx = np.flatnonzero(sigma > SIGMA_MIN)
    assert len(idx) >= 50, f"{arm.key}: only {len(idx)} regular states of {len(sigma)}"
    return idx


def _spd(rng, count: int, n: int, low: float, high: float) -> np.ndarray:
    """Seeded symmetric positive definite matrices with eigenvalues in [low, high]."""
    q, _ = np.linalg.qr(rng.normal(size=(count, n, n)))
    return q @ (rng.uniform(low, high, (count, n, 1)) * np.swapaxes(q, 1, 2))


def _rotations(rng, count: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(count, 3, 3)))
    q = q * np.sign(np.diagonal(r, axis1=1, axis2=2))[:, None, :]
    return q * np.sign(np.linalg.det(q))[:, None, None]


def _axis_angle(u: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rodrigues: rotation by theta about unit u, (count, 3, 3)."""
    k = np.zeros((len(u), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -u[:, 2], u[:, 1], -u[:, 0]
    k = k - np.swapaxes(k, 1, 2)
    s, c = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k)


def _undamped(function, *args):
    """function(..., lam = 0): the generated code warns that the regularisation is off (asserted)."""
    with pytest.warns(RuntimeWarning, match="lam = 0"):
        return function(*args, 0.0)


def _mv(a, b):
    return np.einsum("bij,bj->bi", a, b)


def _gram_det(j):
    return np.linalg.det(j @ np.swapaxes(j, 1, 2))


# ------------------------------------------------------------------ manipulability


def test_manipulability_is_sqrt_det_j_jt(arm):
    """manipulability = sqrt(det(J J^T)) of the 6 x n Jacobian and manipulability_translational that of its
    first 3 rows (numpy's LU determinant of the generated J; the generated code sums squared minors by
    Cauchy-Binet). At q = 0 (outstretched: a singular pose of both arms) it is 0 to rounding, not NaN.
    A failure names the measure and state."""
    q = arm.states["q"]
    t, j = arm.numpy, arm.numpy.jacobian(q)
    full = np.sqrt(np.maximum(_gram_det(j), 0))
    trans = np.sqrt(np.maximum(_gram_det(j[:, :3]), 0))
    sh.assert_close(f"{arm.key}: manipulability", t.manipulability(q), full, TOL, {"q": q})
    sh.assert_close(f"{arm.key}: manipulability_translational", t.manipulability_translational(q), trans, TOL)
    at_zero = float(t.manipulability(np.zeros(arm.n)))
    assert np.isfinite(at_zero) and abs(at_zero) < 1e-7, f"{arm.key}: manipulability at q = 0 is {at_zero!r}"


def test_manipulability_gradient_is_the_derivative_of_the_measure(arm):
    """manipulability_gradient(q, eps) = d/dq sqrt(m^2 + eps^2) with m^2 = det(J J^T) by numpy, the
    derivative by central differences of the generated J (h = 1e-6). A failure names the joint."""
    q, t, eps = arm.states["q"], arm.numpy, 1e-3
    eye = np.eye(arm.n)

    def smooth(x):
        return np.sqrt(np.maximum(_gram_det(t.jacobian(x)), 0) + eps**2)

    fd = np.stack([(smooth(q + FD_STEP * e) - smooth(q - FD_STEP * e)) / (2 * FD_STEP) for e in eye], axis=1)
    sh.assert_close(f"{arm.key}: manipulability gradient", t.manipulability_gradient(q, eps), fd, 1e-6, {"q": q})


# ------------------------------------------------------------------ pseudo-inverse and projectors


def test_damped_pseudo_inverse(arm):
    """pseudo_inverse(q, lam) = J^T (J J^T + lam^2 I)^-1 (numpy solve), at lam = 1e-3 on every state
    (singular ones too: the damping keeps it finite) and J J^+ = I at lam = 0 on the regular states."""
    q, t = arm.states["q"], arm.numpy
    j, lam = t.jacobian(q), 1e-3
    jt = np.swapaxes(j, 1, 2)
    want = np.swapaxes(np.linalg.solve(j @ jt + lam**2 * np.eye(6), j), 1, 2)
    sh.assert_close(f"{arm.key}: damped pseudo-inverse", t.pseudo_inverse(q, lam), want, 1e-9, {"q": q}, want)
    r = _regular(arm)
    eye = np.broadcast_to(np.eye(6), (len(r), 6, 6))
    sh.assert_close(f"{arm.key}: J J^+ (lam = 0)", j[r] @ _undamped(t.pseudo_inverse, q[r]), eye, 1e-9)


def test_static_projector_is_the_orthogonal_projector_onto_the_nullspace(arm):
    """At lam = 0, regular states: N = I - J^+ J is symmetric, N^2 = N, J N = 0, and its trace is n - 6
    (the self-motion's dimension: 1 on the Panda, 0 on the UR5). A failure names the identity."""
    r = _regular(arm)
    q, t, n = arm.states["q"][r], arm.numpy, arm.n
    proj, j = _undamped(t.nullspace_projector_static, q), t.jacobian(q)
    sh.assert_close(f"{arm.key}: static N - N^T", proj - np.swapaxes(proj, 1, 2), 0 * proj, 1e-10)
    sh.assert_close(f"{arm.key}: static N^2 = N", proj @ proj, proj, 1e-9)
    sh.assert_close(f"{arm.key}: J N_static = 0", j @ proj, 0 * j, 1e-9, None, j)
    trace = np.trace(proj, axis1=1, axis2=2)
    assert np.allclose(trace, n - 6, atol=1e-9), f"{arm.key}: trace N = {trace[:3]} (expected {n - 6})"


def test_dynamic_projector_is_dynamically_consistent(arm):
    """The dynamically consistent torque projector N = I - J^T Lambda J M^-1 at lam = 0, regular states:
    N^2 = N and J M^-1 N = 0 (a torque through N gives no task acceleration), with M from the generated
    mass matrix and numpy's solve; at lam = 1e-3 it is I - J^T (J M^-1 J^T + lam^2 I)^-1 J M^-1.
    A failure names the identity."""
    t, n = arm.numpy, arm.n
    r = _regular(arm)
    q = arm.states["q"]
    proj = _undamped(t.nullspace_projector, q[r])
    j, m = t.jacobian(q[r]), t.mass_matrix(q[r])
    minv_jt = np.linalg.solve(m, np.swapaxes(j, 1, 2))
    sh.assert_close(f"{arm.key}: dynamic N^2 = N", proj @ proj, proj, 1e-9)
    j_minv = np.swapaxes(minv_jt, 1, 2)  # J M^-1 (M symmetric)
    sh.assert_close(f"{arm.key}: J M^-1 N = 0", j_minv @ proj, 0 * j_minv, 1e-9, None, j_minv)
    lam = 1e-3
    j, m = t.jacobian(q), t.mass_matrix(q)
    j_minv = np.swapaxes(np.linalg.solve(m, np.swapaxes(j, 1, 2)), 1, 2)
    lam_inv = j_minv @ np.swapaxes(j, 1, 2) + lam**2 * np.eye(6)
    want = np.eye(n) - np.swapaxes(j, 1, 2) @ np.linalg.solve(lam_inv, j_minv)
    sh.assert_close(f"{arm.key}: dynamic N at lam = 1e-3", t.nullspace_projector(q, lam), want, 1e-8, {"q": q})


# ------------------------------------------------------------------ pose error and laws


def test_pose_error_is_sin_theta_u(arm):
    """pose_error(q, x_d, R_d) = [p - x_d; sin(theta) u] when R_d = Rot(u, theta)^T R (the rotation from R_d
    to R is (theta, u)), theta up to 3 rad, p and R from the generated fk; at R_d = R it is [p - x_d; 0].
    A failure names the part (position or orientation)."""
    rng = np.random.default_rng(sh.seed_of(arm.key) + 1)
    q, t = arm.states["q"], arm.numpy
    count = len(q)
    pos, rot = t.fk(q)
    u = rng.normal(size=(count, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    theta = rng.uniform(0, 3.0, count)
    r_d = np.swapaxes(_axis_angle(u, theta), 1, 2) @ rot
    x_d = pos + rng.uniform(-0.3, 0.3, (count, 3))
    e = t.pose_error(q, x_d, r_d)
    sh.assert_close(f"{arm.key}: position error", e[:, :3], pos - x_d, 1e-13)
    sh.assert_close(f"{arm.key}: orientation error sin(theta) u", e[:, 3:], np.sin(theta)[:, None] * u, 1e-12)
    sh.assert_close(f"{arm.key}: orientation error at R_d = R", t.pose_error(q, pos, rot), 0 * e, 1e-14)


def _law_inputs(arm):
    rng = np.random.default_rng(sh.seed_of(arm.key) + 2)
    s, n = arm.states, arm.n
    count = len(s["q"])
    pos, _ = arm.numpy.fk(s["q"])
    return {
        "x_d": pos + rng.uniform(-0.1, 0.1, (count, 3)),
        "R_d": _rotations(rng, count),
        "K": _spd(rng, count, 6, 10.0, 500.0),
        "D": _spd(rng, count, 6, 1.0, 50.0),
        "D_null": _spd(rng, count, n, 0.5, 5.0),
        "K_p": _spd(rng, count, n, 10.0, 200.0),
        "K_d": _spd(rng, count, n, 1.0, 20.0),
        "q_d": s["q"] + rng.uniform(-0.2, 0.2, (count, n)),
        "b": rng.uniform(0.0, 1.0, (count, n)),
    }


def test_joint_space_laws(arm):
    """gravity_compensation = g; joint_pd = -K_p (q - q_d) - K_d dq + g; nullspace_damping = -N D_null dq
    (dynamic and static projectors, lam = 1e-3); joint_pd_nullspace_damping is their sum. N, g from the
    generated functions proven above. A failure names the law."""
    t, s, x = arm.numpy, arm.states, _law_inputs(arm)
    q, dq, lam = s["q"], s["dq"], 1e-3
    g = t.gravity_torque(q)
    pd = -_mv(x["K_p"], q - x["q_d"]) - _mv(x["K_d"], dq) + g
    null = -_mv(t.nullspace_projector(q, lam), _mv(x["D_null"], dq))
    null_static = -_mv(t.nullspace_projector_static(q, lam), _mv(x["D_null"], dq))
    sh.assert_close(f"{arm.key}: gravity_compensation", t.gravity_compensation(q), g, 1e-14)
    sh.assert_close(f"{arm.key}: joint_pd", t.joint_pd(q, dq, x["q_d"], x["K_p"], x["K_d"]), pd, 1e-12)
    sh.assert_close(f"{arm.key}: nullspace_damping", t.nullspace_damping(q, dq, x["D_null"], lam), null, 1e-9)
    sh.assert_close(
        f"{arm.key}: nullspace_damping_static", t.nullspace_damping_static(q, dq, x["D_null"], lam), null_static, 1e-9
    )
    both = t.joint_pd_nullspace_damping(q, dq, x["q_d"], x["K_p"], x["K_d"], x["D_null"], lam)
    sh.assert_close(f"{arm.key}: joint_pd_nullspace_damping", both, pd + null, 1e-9)


def test_cartesian_impedance_and_complete_control(arm):
    """cartesian_impedance = J^T (-K e - D J dq) + g with e = pose_error; singularity_avoidance = -dU/dq,
    U = k_s / (2 (m^2 + eps)) while m < m_threshold (m^2 = det(J J^T) by numpy, dU/dq by central
    differences), 0 above; complete_control = impedance + N (-D_null dq) + N tau_avoid. A failure names
    the law."""
    t, s, x = arm.numpy, arm.states, _law_inputs(arm)
    q, dq, lam, eps, k_s = s["q"], s["dq"], 1e-3, 1e-6, 0.01
    j = t.jacobian(q)
    e = t.pose_error(q, x["x_d"], x["R_d"])
    imp = np.einsum("bji,bj->bi", j, -_mv(x["K"], e) - _mv(x["D"], _mv(j, dq))) + t.gravity_torque(q)
    got = t.cartesian_impedance(q, dq, x["x_d"], x["R_d"], x["K"], x["D"])
    sh.assert_close(f"{arm.key}: cartesian_impedance", got, imp, 1e-11)

    m = np.sqrt(np.maximum(_gram_det(j), 0))
    threshold = float(np.median(m))  # half the states inside the avoidance region

    def potential(x_q):
        m2 = np.maximum(_gram_det(t.jacobian(x_q)), 0)
        return k_s / (2 * (m2 + eps))

    eye = np.eye(arm.n)
    grad = np.stack([(potential(q + FD_STEP * v) - potential(q - FD_STEP * v)) / (2 * FD_STEP) for v in eye], axis=1)
    avoid = np.where((m < threshold)[:, None], -grad, 0.0)
    away = np.abs(m - threshold) > 1e-4  # the switch itself: finite differences straddle it
    got = t.singularity_avoidance(q, k_s, threshold, eps)
    sh.assert_close(f"{arm.key}: singularity_avoidance", got[away], avoid[away], 1e-5, None, got[away])
    assert np.all(got[m > threshold + 1e-4] == 0.0), f"{arm.key}: avoidance acts above the threshold"

    proj = t.nullspace_projector(q, lam)
    total = imp + _mv(proj, -_mv(x["D_null"], dq)) + _mv(proj, got)
    complete = t.complete_control(q, dq, x["x_d"], x["R_d"], x["K"], x["D"], x["D_null"], k_s, threshold, eps, lam)
    sh.assert_close(f"{arm.key}: complete_control", complete, total, 1e-9)


def test_operational_space_law_gives_the_task_its_reference_dynamics(arm):
    """Under operational_space_control (lam = 0, regular states) applied to the generated forward dynamics
    with the viscous friction the law compensates (plant torque tau - b dq), the task acceleration
    d/dt (J dq) = J ddq + Jdot dq equals -K e - D J dq, whatever D_null does (its term lies in the
    dynamically consistent nullspace). A failure names the state and task row: a wrong Lambda, a missing
    Jdot dq or C dq term, or a nullspace term that leaks into the task."""
    r = _regular(arm)
    t, x = arm.numpy, {k: v[r] for k, v in _law_inputs(arm).items()}
    q, dq = arm.states["q"][r], arm.states["dq"][r]
    tau = _undamped(t.operational_space_control, q, dq, x["x_d"], x["R_d"], x["K"], x["D"], x["b"], x["D_null"])
    ddq = t.forward_dynamics(q, dq, tau - x["b"] * dq)
    j = t.jacobian(q)
    task = _mv(j, ddq) + t.jacobian_dot_times_dq(q, dq)
    e = t.pose_error(q, x["x_d"], x["R_d"])
    want = -_mv(x["K"], e) - _mv(x["D"], _mv(j, dq))
    sh.assert_close(f"{arm.key}: task acceleration under the operational-space law", task, want, 1e-8, None, want)
    # the nullspace part alone moves the arm but not the task
    zero6 = np.zeros((len(r), 6, 6))
    law = t.operational_space_control
    idle = _undamped(law, q, dq, x["x_d"], x["R_d"], zero6, zero6, x["b"], x["D_null"])
    idle0 = _undamped(law, q, dq, x["x_d"], x["R_d"], zero6, zero6, x["b"], 0 * x["D_null"])
    diff = idle - idle0
    j_minv = np.swapaxes(np.linalg.solve(t.mass_matrix(q), np.swapaxes(j, 1, 2)), 1, 2)
    sh.assert_close(f"{arm.key}: J M^-1 (nullspace term)", _mv(j_minv, diff), 0 * dq[:, :6], 1e-9, None, diff)


# ------------------------------------------------------------------ observer


def test_observer_step_is_its_formula(arm):
    """observer_init = (M dq, 0); observer_step: sigma' = sigma + dt (tau + C^T dq - g + tau_hat),
    tau_hat' = K_I (M dq - sigma'), with C, M, g the generated functions and numpy's products."""
    rng = np.random.default_rng(sh.seed_of(arm.key) + 3)
    t, s, n = arm.numpy, arm.states, arm.n
    q, dq, tau = s["q"], s["dq"], s["tau"]
    sigma0, hat0 = t.observer_init(q, dq)
    p = _mv(t.mass_matrix(q), dq)
    sh.assert_close(f"{arm.key}: observer_init sigma", sigma0, p, 1e-13)
    assert np.all(hat0 == 0.0)
    k_i, dt = _spd(rng, len(q), n, 5.0, 50.0), 1e-3
    sigma, hat = rng.normal(size=(2, len(q), n))
    got_sigma, got_hat = t.observer_step(q, dq, tau, k_i, dt, sigma, hat)
    ct_dq = np.einsum("bji,bj->bi", t.coriolis_matrix(q, dq), dq)
    want_sigma = sigma + dt * (tau + ct_dq - t.gravity_torque(q) + hat)
    sh.assert_close(f"{arm.key}: observer sigma", got_sigma, want_sigma, 1e-12)
    sh.assert_close(f"{arm.key}: observer tau_hat", got_hat, _mv(k_i, p - want_sigma), 1e-10)


def test_observer_recovers_a_constant_external_torque(arm):
    """The arm under joint PD + g (plant: generated forward dynamics, RK4 at 1 ms) with a constant
    external torque tau_ext on every joint; the observer, stepped at 1 ms with K_I = 50 I from the
    commanded torque and the measured q, dq, estimates tau_ext to 1 % after 1 s (its error decays as
    exp(-50 t); what is left is the explicit-Euler step's O(dt) lag while the arm still moves: 1.4 % on
    the UR5 at 0.5 s). A failure means the observer's model
    (C^T dq, g, p) is not the plant's."""
    t, n = arm.numpy, arm.n
    rng = np.random.default_rng(sh.seed_of(arm.key) + 4)
    count, dt, steps = 4, 1e-3, 1000
    q = arm.states["q"][1 : 1 + count].copy()
    dq = np.zeros_like(q)
    q_d = q + rng.uniform(-0.3, 0.3, q.shape)
    # gains per joint from its own inertia (omega = 10 rad/s, critically damped): the light wrists stay
    # well inside RK4's stability region at 1 ms
    inertia = np.diagonal(t.mass_matrix(q), axis1=1, axis2=2)
    k_p, k_d = (np.einsum("bi,ij->bij", c * inertia, np.eye(n)) for c in (100.0, 20.0))
    tau_ext = rng.uniform(-2.0, 2.0, (count, n))
    k_i = np.broadcast_to(50.0 * np.eye(n), (count, n, n))
    sigma, hat = t.observer_init(q, dq)

    def accel(x, v, tau_cmd):
        return t.forward_dynamics(x, v, tau_cmd + tau_ext)

    for _ in range(steps):
        tau = t.joint_pd(q, dq, q_d, k_p, k_d)
        sigma, hat = t.observer_step(q, dq, tau, k_i, dt, sigma, hat)
        q, dq = sh.rk4_step(lambda x, v, held=tau: accel(x, v, held), q, dq, dt)
    err = np.abs(hat - tau_ext).max() / np.abs(tau_ext).max()
    assert err < 1e-2, f"{arm.key}: observer estimate off by {err:.3g} of |tau_ext| after 1 s: {hat[0]} vs {tau_ext[0]}"


# ------------------------------------------------------------------ the C build


CONTROL_FUNCTIONS = (
    "manipulability",
    "manipulability_translational",
    "manipulability_gradient",
    "pseudo_inverse",
    "nullspace_projector",
    "nullspace_projector_static",
    "pose_error",
    "gravity_compensation",
    "joint_pd",
    "cartesian_impedance",
    "nullspace_damping",
    "nullspace_damping_static",
    "singularity_avoidance",
    "complete_control",
    "operational_space_control",
    "joint_pd_nullspace_damping",
    "observer_init",
    "observer_step",
)


@pytest.mark.parametrize("target", ("c_double", "c_double_folded"))
def test_c_build_control_functions_equal_numpy(arm, target):
    """Every control function of the double C build (params and folded) returns the numpy target's values
    at the same inputs (law inputs as above, lam = 1e-3, eps = 1e-6, a median threshold) to 1e-10.
    A failure names the function and output."""
    t, c, s, x = arm.numpy, arm.target(target), arm.states, _law_inputs(arm)
    q, dq, tau = s["q"], s["dq"], s["tau"]
    m_thr = float(np.median(t.manipulability(q)))
    rng = np.random.default_rng(sh.seed_of(arm.key) + 5)
    sigma, hat = rng.normal(size=(2, *q.shape))
    k_i = _spd(rng, len(q), arm.n, 5.0, 50.0)
    args = {
        "manipulability": (q,),
        "manipulability_translational": (q,),
        "manipulability_gradient": (q, 1e-6),
        "pseudo_inverse": (q, 1e-3),
        "nullspace_projector": (q, 1e-3),
        "nullspace_projector_static": (q, 1e-3),
        "pose_error": (q, x["x_d"], x["R_d"]),
        "gravity_compensation": (q,),
        "joint_pd": (q, dq, x["q_d"], x["K_p"], x["K_d"]),
        "cartesian_impedance": (q, dq, x["x_d"], x["R_d"], x["K"], x["D"]),
        "nullspace_damping": (q, dq, x["D_null"], 1e-3),
        "nullspace_damping_static": (q, dq, x["D_null"], 1e-3),
        "singularity_avoidance": (q, 0.01, m_thr, 1e-6),
        "complete_control": (q, dq, x["x_d"], x["R_d"], x["K"], x["D"], x["D_null"], 0.01, m_thr, 1e-6, 1e-3),
        "operational_space_control": (q, dq, x["x_d"], x["R_d"], x["K"], x["D"], x["b"], x["D_null"], 1e-3),
        "joint_pd_nullspace_damping": (q, dq, x["q_d"], x["K_p"], x["K_d"], x["D_null"], 1e-3),
        "observer_init": (q, dq),
        "observer_step": (q, dq, tau, k_i, 1e-3, sigma, hat),
    }
    assert set(args) == set(CONTROL_FUNCTIONS)
    for name in CONTROL_FUNCTIONS:
        want, got = getattr(t, name)(*args[name]), getattr(c, name)(*args[name])
        want = want if isinstance(want, tuple) else (want,)
        got = got if isinstance(got, tuple) else (got,)
        for k, (a, b) in enumerate(zip(got, want)):
            sh.assert_close(
                f"{arm.key} {target} {name} output {k}", np.reshape(a, (len(q), -1)), b.reshape(len(q), -1), TOL
            )
