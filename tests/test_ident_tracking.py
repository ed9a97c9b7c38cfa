"""The identification run (ident/tracking.py): a plant following an excitation under computed torque
on a nominal model, RK4 with the torque held over each step, the simulator's measurement noise.

Oracles: the generated numpy module (a code path separate from the C the run calls) for the inverse
dynamics (torque_regressor times derive.regressor's exact theta), the mass matrix and the bias terms;
scipy's solve_ivp (DOP853, rtol = atol = 1e-12) on the logged held torques; the energy balance from the
robot file's geometry; sim.noise for the noise samples.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from armgen.modules import import_generated
from derive.regressor import parameter_vector
from derive.robot import load_robot
from ident.excitation import random_start
from ident.tracking import DEFAULT_KD, DEFAULT_KP, TrackingError, track
from sim.noise import measurement_noise
from sim.scenario import load_scenario
from sim.trajectory import read_csv, write_csv

ROOT = Path(__file__).resolve().parents[1]
ARM3 = ROOT / "robots" / "planar3.yaml"


@cache
def robot():
    return load_robot(ARM3)


@cache
def numpy_module():
    return import_generated(ROOT / "generated" / "python" / "arm3.py", "generated_arm3_numpy_tracking")


@cache
def excitation():
    """A seeded random Fourier series scaled to the default limits (no optimisation: quick)."""
    return random_start(robot(), seed=5)


@cache
def nominal_run(dt: float = 1e-3, duration: float = 2.0):
    return track(robot(), excitation(), duration=duration, dt=dt)


def theta() -> np.ndarray:
    return np.array([float(v) for v in parameter_vector(robot())])


def test_plant_equal_to_the_nominal_model_tracks_to_the_hold_error_only():
    """Plant = nominal model (friction the file's damping, compensated), no noise: the start is the
    excitation's and the error stays below 1e-3 rad over 2 s; halving dt halves it (1.8 .. 2.2), so
    it is the zero-order hold's O(dt) lag and not a model mismatch (which would not shrink)."""
    coarse, fine = nominal_run(1e-3), nominal_run(5e-4)
    e = excitation()
    err = [np.abs(r.q - e.evaluate(r.t)[0]).max() for r in (coarse, fine)]
    q_d, dq_d, _ = e.evaluate(coarse.t)
    assert np.array_equal(coarse.q[0], q_d[0]) and np.array_equal(coarse.dq[0], dq_d[0])
    assert err[0] < 1e-3, err
    assert 1.8 < err[0] / err[1] < 2.2, err
    assert coarse.t.shape == (2001,) and coarse.t[-1] == 2.0 and coarse.t[1] == 1e-3


def test_the_logged_torque_is_the_nominal_inverse_dynamics_at_the_logged_state():
    """tau_k = Y(q_k, dq_k, a_k) theta with a_k = ddq_d + K_d (dq_d - dq_k) + K_p (q_d - q_k): the
    numpy module's regressor and the exact theta (fv included), to 1e-12 relative. Fails if the law
    uses another state than row k's, another time than t_k, or drops a term."""
    r = nominal_run()
    q_d, dq_d, ddq_d = excitation().evaluate(r.t)
    a = ddq_d + DEFAULT_KD * (dq_d - r.dq_meas) + DEFAULT_KP * (q_d - r.q_meas)
    want = numpy_module().torque_regressor(r.q, r.dq, a) @ theta()
    scale = np.abs(want).max()
    assert np.abs(r.tau - want).max() < 1e-12 * scale, np.abs(r.tau - want).max() / scale
    assert np.array_equal(r.q_meas, r.q) and np.array_equal(r.dq_meas, r.dq)
    assert np.array_equal(r.tau_task, r.tau)


def _numpy_accel(q, dq, u):
    """ddq from the numpy module's M, c, g (not the C forward_dynamics the run integrates)."""
    np_mod = numpy_module()
    return np.linalg.solve(np_mod.mass_matrix(q), u - np_mod.coriolis_torque(q, dq) - np_mod.gravity_torque(q))


def test_rk4_agrees_with_solve_ivp_on_the_logged_held_torques():
    """With viscous friction and a torque offset in the plant: DOP853 at rtol = atol = 1e-12, each step
    from the previous reference state with the logged tau_k held and the numpy module's dynamics,
    agrees with the run to 1e-9 rad and 1e-8 rad/s over 0.3 s. Fails if the hold, the friction, the
    offset or the step differ from the integrator's. (Coulomb friction is discontinuous at reversals,
    which a tight-tolerance integrator does not step over; the energy balance checks it.)"""
    fo, fv = np.array([0.2, -0.1, 0.05]), np.array([1.0, 1.0, 1.0])
    r = track(robot(), excitation(), duration=0.3, offset=fo)
    x = np.concatenate([r.q[0], r.dq[0]])
    ref = [x]
    for k in range(r.t.size - 1):

        def rate(_t, y, u=r.tau[k]):
            return np.concatenate([y[3:], _numpy_accel(y[:3], y[3:], u - fv * y[3:] - fo)])

        sol = solve_ivp(rate, (0.0, 1e-3), x, method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        ref.append(x)
    ref = np.array(ref)
    assert np.abs(r.q - ref[:, :3]).max() < 1e-9, np.abs(r.q - ref[:, :3]).max()
    assert np.abs(r.dq - ref[:, 3:]).max() < 1e-8, np.abs(r.dq - ref[:, 3:]).max()
    assert np.array_equal(r.tau_friction, -(fv * r.dq + fo))


def _potential(q) -> np.ndarray:
    """V(q) = g sum_j m_j y_com_j from the robot file (planar, gravity along -y)."""
    rb = robot()
    phi = np.cumsum(q, axis=1)
    y, v = np.zeros(q.shape[0]), np.zeros(q.shape[0])
    for j, link in enumerate(rb.links):
        v += float(link.mass) * (y + float(link.com) * np.sin(phi[:, j]))
        y = y + float(link.length) * np.sin(phi[:, j])
    return float(rb.gravity) * v


@pytest.mark.parametrize("fc, tolerance", [(0.0, 2e-5), (0.5, 1e-3)], ids=["viscous", "viscous_and_coulomb"])
def test_friction_dissipates_energy_by_the_power_balance(fc, tolerance):
    """E = T + V of the plant changes by the work of the held torque (tau_k . (q_k+1 - q_k), exact for
    a held torque) plus the friction's work (trapezoid of tau_friction . dq, which must be negative)
    over 2 s with fv = 1: to 2e-5 of the friction's work (the trapezoid's O(dt^2)) with fc = 0, to
    1e-3 with fc = 0.5 (sign(dq) switches inside steps and chatters where a joint sticks: first order
    in dt). Fails if the friction's sign, or its Coulomb part, in the plant is not what the log says."""
    fc = np.full(3, fc)
    r = track(robot(), excitation(), duration=2.0, coulomb=fc)
    assert np.array_equal(r.tau_friction, -(1.0 * r.dq + fc * np.sign(r.dq)))
    mass = numpy_module().mass_matrix(r.q)
    energy = 0.5 * np.einsum("ki,kij,kj->k", r.dq, mass, r.dq) + _potential(r.q)
    w_tau = np.sum(r.tau[:-1] * np.diff(r.q, axis=0))
    power = np.sum(r.tau_friction * r.dq, axis=1)
    w_friction = float(np.sum(0.5 * (power[1:] + power[:-1])) * 1e-3)
    assert w_friction < 0, w_friction
    residual = energy[-1] - energy[0] - w_tau - w_friction
    assert abs(residual) < tolerance * abs(w_friction), (residual, w_friction)


def test_noise_columns_are_sim_noise_samples_for_the_same_seed():
    """With Task 11's noise block (seed 23341), q_meas - q and dq_meas - dq are bit for bit
    sim.noise.measurement_noise's samples (q_meas = q + sample, as the C loop adds them); the
    controller sees the measurement: the logged torque follows q_meas, not q."""
    noise = load_scenario(ROOT / "sim" / "scenarios" / "task11_observer_noise.yaml").noise
    r = track(robot(), excitation(), duration=0.5, noise=noise)
    drawn = measurement_noise(noise, 3, 500, 1e-3)
    assert np.array_equal(r.q_meas, r.q + drawn["q"]) and np.array_equal(r.dq_meas, r.dq + drawn["dq"])
    q_d, dq_d, ddq_d = excitation().evaluate(r.t)
    a = ddq_d + DEFAULT_KD * (dq_d - r.dq_meas) + DEFAULT_KP * (q_d - r.q_meas)
    want = numpy_module().torque_regressor(r.q_meas, r.dq_meas, a) @ theta()
    assert np.abs(r.tau - want).max() < 1e-12 * np.abs(want).max()


def test_the_run_writes_the_simulators_csv(tmp_path):
    """sim.trajectory.write_csv writes the run with the simulator's header (that of a `sim run`
    trajectory.csv for this robot), and the TCP columns are the generated fk / tcp_velocity of q."""
    r = nominal_run()
    path = tmp_path / "trajectory.csv"
    write_csv(r, path)
    header = path.read_text(encoding="utf-8").splitlines()[0].split(",")
    sim_header = (
        ["t"]
        + [f"{p}{i}" for p in ("q", "dq", "tau") for i in (1, 2, 3)]
        + ["x", "y", "phi", "dx", "dy", "dphi"]
        + [f"{p}{i}" for p in ("tau_hat", "tau_ext", "tau_contact", "tau_friction", "tau_task") for i in (1, 2, 3)]
        + [f"{p}{i}" for p in ("q_meas", "dq_meas") for i in (1, 2, 3)]
        + ["Fx", "Fy", "penetration", "manipulability", "manipulability_report"]
    )
    assert header == sim_header, header
    cols = read_csv(path)
    assert np.allclose(cols["q2"], r.q[:, 1], rtol=1e-9, atol=1e-12)
    np_mod = numpy_module()
    assert np.allclose(r.pose, np_mod.fk(r.q), atol=1e-12)
    assert np.allclose(r.tcp_velocity, np_mod.tcp_velocity(r.q, r.dq), atol=1e-12)
    assert np.allclose(r.manipulability_report, np_mod.manipulability_report(r.q), atol=1e-12)
    assert not np.any(r.tau_hat) and not np.any(r.contact_force) and not np.any(r.penetration)


def test_inconsistent_runs_are_refused():
    """An excitation for 3 joints on a 4-joint plant, a duration that is not whole steps, and a noise
    hold that is not whole steps are refused in one line before anything runs."""
    e = excitation()
    with pytest.raises(TrackingError, match="joint counts differ"):
        track(load_robot(ROOT / "robots" / "planar4.yaml"), e, duration=0.01)
    with pytest.raises(TrackingError, match="duration"):
        track(robot(), e, duration=0.0105)
    noise = load_scenario(ROOT / "sim" / "scenarios" / "task11_observer_noise.yaml").noise
    with pytest.raises(TrackingError, match="sample_time"):
        track(robot(), e, duration=0.3, dt=0.03, noise=noise)
    assert math.isfinite(e.condition_number)
