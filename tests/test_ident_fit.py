"""The least squares and the physical projection of ident: standard errors and the consistency bounds.

Oracles: a seeded Monte-Carlo spread of the estimates (standard errors), the bounds themselves and the
exact K (physical projection), the prior robot file (a fit that needs no change returns it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from derive.robot import load_robot
from ident.fit import FitError, Rows, identification, solve
from ident.physical import constraint_values, physical, prior_theta
from sim.model import GeneratedModel

ROOT = Path(__file__).resolve().parents[1]
ROBOT = load_robot(ROOT / "robots" / "planar3.yaml")


@pytest.fixture(scope="module")
def model():
    return GeneratedModel(ROBOT)


@pytest.fixture(scope="module")
def info(model):
    return identification(model)


def _regressor(model, samples=200, seed=5):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (samples, 3))
    dq = rng.uniform(-2, 2, (samples, 3))
    ddq = rng.uniform(-5, 5, (samples, 3))
    return np.asarray(model.base_torque_regressor(q, dq, ddq)).reshape(-1, 15)


def test_standard_errors_match_a_monte_carlo_spread(model, info):
    """sigma^2 (A^T A)^-1 with sigma from the residual: over 400 seeded noise draws (white, 0.05 N m) the
    spread of every estimate matches its mean reported standard error within 12 % (the Monte-Carlo's own
    error is ~3.5 %), and sigma itself within 3 %. A covariance missing sigma^2, a wrong degrees-of-freedom
    count or (A A^T)^-1 would differ by far more."""
    A = _regressor(model)
    theta_b = info.K @ (prior_theta(ROBOT) + np.r_[np.zeros(9), [0, 0.3, 0.05] * 3])
    rng = np.random.default_rng(11)
    noise = 0.05
    estimates, stds, sigmas = [], [], []
    for _ in range(400):
        b = A @ theta_b + noise * rng.standard_normal(A.shape[0])
        sol = solve(Rows(A=A, b=b, n=3, t=np.zeros(A.shape[0] // 3), scale=1.0), info.base_names)
        estimates.append(sol.theta_b)
        stds.append(sol.std)
        sigmas.append(sol.sigma)
    spread = np.std(estimates, axis=0, ddof=1)
    ratio = spread / np.mean(stds, axis=0)
    assert np.all(np.abs(ratio - 1) < 0.12), ratio
    assert abs(np.mean(sigmas) / noise - 1) < 0.03
    assert np.abs(np.mean(estimates, axis=0) - theta_b).max() < 4 * spread.max() / np.sqrt(400)


def test_the_condition_number_is_the_stacked_regressors(model, info):
    """The reported condition number is the 2-norm one of the stacked rows (numpy's), and the rms residual
    of an exact system is at rounding level."""
    A = _regressor(model, samples=50)
    theta_b = info.K @ prior_theta(ROBOT)
    sol = solve(Rows(A=A, b=A @ theta_b, n=3, t=np.zeros(50), scale=1.0), info.base_names)
    assert sol.condition == pytest.approx(np.linalg.cond(A), rel=1e-10)
    assert sol.rms < 1e-12 and np.allclose(sol.theta_b, theta_b, rtol=1e-12)


def test_a_prior_that_fits_is_returned_unchanged(info):
    """theta_b = K theta of the robot file itself: the closest consistent theta is the file's own."""
    theta = prior_theta(ROBOT)
    phys = physical(info, info.K @ theta, ROBOT)
    assert np.allclose(phys.theta, theta, rtol=1e-12, atol=1e-15)
    assert phys.distance < 1e-10


# Link 3's true (m, mx, zz): light with its com near its end (the prior's masses then make a link before it
# inconsistent), or heavy with a small zz3 (the prior's m3 = 3 gives zz3 - mx3^2/m3 < 0).
LINK3 = {"com near the end": (0.5, 0.15, 0.5 * 0.3**2 + 0.001), "small inertia": (4.0, 0.5, 0.07)}


@pytest.mark.parametrize("case", list(LINK3))
def test_the_projection_meets_every_bound_and_k_theta(info, case):
    """From base parameters whose nearest point of K theta = theta_b (from the prior) breaks a bound, the
    projection returns a theta that meets every bound, checked here from theta itself: m > 0,
    0 <= mx <= m l, I = zz - mx^2/m > 0, fv, fc >= 0, with K theta = theta_b to 1e-9; the written values
    are a valid robot file's (0 <= com <= l, inertia > 0)."""
    theta = prior_theta(ROBOT)
    true = theta.copy()
    true[6:9] = LINK3[case]
    true[9:] = [1.1, 0.2, 0.01] * 3
    theta_b = info.K @ true
    lengths = np.array([float(link.length) for link in ROBOT.links])
    g, _ = constraint_values(theta + np.linalg.lstsq(info.K, theta_b - info.K @ theta, rcond=None)[0], lengths)
    assert (g < 0).any()  # the unconstrained nearest point is not consistent: the bounds do work
    phys = physical(info, theta_b, ROBOT)
    rigid = phys.theta[:9].reshape(3, 3)
    m, mx, zz = rigid[:, 0], rigid[:, 1], rigid[:, 2]
    assert (m > 0).all() and (mx >= 0).all() and (mx <= m * lengths * (1 + 1e-12)).all()
    assert (zz - mx**2 / m > 0).all(), zz - mx**2 / m
    assert (phys.theta[9::3] >= 0).all() and (phys.theta[10::3] >= 0).all()
    assert np.abs(info.K @ phys.theta - theta_b).max() < 1e-9 * np.abs(theta_b).max()
    for link in phys.links:
        assert 0 <= link["com"] <= float(link["length"]) and link["inertia"] > 0 and link["mass"] > 0


@pytest.mark.parametrize(
    "change, named",
    [
        (lambda tb, names: tb.__setitem__(names.index("fv2"), -0.2), "fv2 is fixed by the fit at -0.2"),
        (lambda tb, names: tb.__setitem__(names.index("fc1"), -0.1), "fc1 is fixed by the fit at -0.1"),
        (lambda tb, names: tb.__setitem__(names.index("mx3"), -0.05), "mx3 >= 0"),
        (lambda tb, names: tb.__setitem__(names.index("zz3"), -0.01), "zz3 - mx3^2/m3 > 0"),
    ],
)
def test_impossible_base_parameters_fail_naming_the_bound(info, change, named):
    """Base parameters no consistent robot has (negative friction, the last link's com behind its joint, a
    negative inertia) fail in one line naming the bound, not with a silently inconsistent robot file."""
    theta_b = info.K @ prior_theta(ROBOT)
    change(theta_b, list(info.base_names))
    with pytest.raises(FitError) as exc:
        physical(info, theta_b, ROBOT)
    message = str(exc.value)
    assert "\n" not in message and "no physically consistent robot" in message and named in message, message


def _held_noise(rng, rows: int, hold: int, sigma: float, n: int) -> np.ndarray:
    """Gaussian noise of standard deviation sigma held over `hold` samples (Task 11's band-limited noise)."""
    draws = rng.normal(0.0, sigma, (rows // hold + 1, n))
    return np.repeat(draws, hold, axis=0)[:rows]


def test_fused_angles_average_the_angle_noise_and_keep_the_motion():
    """fused_angles (the complementary filter: integrated velocity plus the windowed mean of what is left)
    on a seeded three-joint motion with Task 11's noise levels (angles: 0.032 rad held 0.1 s; velocities:
    0.001 rad/s held 0.1 s), 60 s at 1 kHz: the angle error falls from 0.032 rad to below 0.003 rad on every
    joint, and with noise-free signals the motion comes back to the trapezoidal integration's error
    (< 1e-6 rad). Without the windowed mean (the integral alone) the constant offset stays; without the
    integral (the mean alone) the motion is lost: both fail."""
    from ident.signals import fused_angles

    dt, rows = 1e-3, 60_001
    t = np.arange(rows) * dt
    w = 2 * np.pi * np.array([0.1, 0.23, 0.37])
    q = 0.7 * np.sin(w * t[:, None]) + np.array([-1.5, 0.3, 0.1])
    dq = 0.7 * w * np.cos(w * t[:, None])
    rng = np.random.default_rng(11)
    q_meas = q + _held_noise(rng, rows, 100, 0.032, 3)
    dq_meas = dq + _held_noise(rng, rows, 100, 0.001, 3)
    error = fused_angles(q_meas, dq_meas, dt, 60.0) - q
    assert (q_meas - q).std(axis=0).min() > 0.025
    assert np.sqrt(np.mean(error**2, axis=0)).max() < 3e-3, np.sqrt(np.mean(error**2, axis=0))
    assert np.abs(fused_angles(q, dq, dt, 60.0) - q).max() < 1e-6
    assert fused_angles(q_meas, dq_meas, dt, 0.0) is q_meas


def test_block_means_are_the_boxcar_means():
    """block_means(x, w)[k] = mean(x[k : k + w]) along axis 0, for matrices of rows too (the torque path
    averages regressor rows and torques with it); width 1 returns x."""
    from ident.signals import block_means

    x = np.random.default_rng(3).normal(size=(50, 2, 4))
    got = block_means(x, 7)
    assert got.shape == (44, 2, 4)
    for k in (0, 13, 43):
        np.testing.assert_allclose(got[k], x[k : k + 7].mean(axis=0), rtol=0, atol=1e-14)
    assert block_means(x, 1) is x
