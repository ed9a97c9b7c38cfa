"""Wall contact (Task 10) and the momentum observer (Tasks 10-12).

The observer's ideal is the first-order lag tau_hat' = K_I (tau_ext - tau_hat)
of Problem 2.4.5, with tau_ext everything the rigid-body model lacks: the
wall's J^T F and the plant's joint friction. The oracle filters the recorded
true external torque through that lag exactly (sim.analysis.first_order_lag).
"""

from __future__ import annotations

import numpy as np
from sim_helpers import run, worst

from sim import analysis
from sim.verdicts import PENETRATION_BOUND_M


def test_tcp_never_passes_the_wall_by_more_than_2_mm():
    tr = run("task10_observer_wall").trajectory
    assert tr.penetration.max() > 0, "the TCP never touched the wall"
    assert tr.penetration.max() < PENETRATION_BOUND_M, (
        f"penetration {tr.penetration.max() * 1e3:.3f} mm at t = {tr.t[tr.penetration.argmax()]:.3f} s "
        f"exceeds {PENETRATION_BOUND_M * 1e3} mm"
    )
    assert tr.pose[:, 0].min() > -0.2 - PENETRATION_BOUND_M, f"x went to {tr.pose[:, 0].min()}"


def test_at_rest_against_the_wall_the_contact_force_balances_the_impedance_spring():
    """Static equilibrium with g compensated and dq = 0: J^T (F_wall + F_spring) = 0 with J
    of full rank, so F_wall = K (x - x_d) - an independent check of the contact model.
    20 s: the self-motion along the wall is damped only by the joint friction."""
    r = run("task10_observer_wall", duration=20.0)
    tr, g = r.trajectory, r.gains
    spring = g.K @ (tr.pose[-1, :2] - g.x_d)
    assert np.abs(tr.dq[-1]).max() < 1e-3, f"not at rest: dq = {tr.dq[-1]}"
    assert np.allclose(tr.contact_force[-1], spring, rtol=0, atol=1e-3), (
        f"wall force {tr.contact_force[-1]} N vs K (x - x_d) = {spring} N"
    )
    expected_depth = spring[0] / r.scenario.wall.stiffness
    assert abs(tr.penetration[-1] - expected_depth) < 1e-6, f"depth {tr.penetration[-1]} vs F/k {expected_depth}"


def test_wall_contact_is_stable_at_the_default_step():
    """After the impact the contact settles: no growing oscillation of the depth."""
    tr = run("task10_observer_wall").trajectory
    t_c = analysis.contact_time(tr)
    late = tr.penetration[tr.t > t_c + 1.0]
    assert late.max() - late.min() < 1e-4, f"depth still varies by {late.max() - late.min():.3g} m 1 s after contact"
    assert np.all(tr.penetration[tr.t > t_c + 0.2] > 0), "the TCP bounced off the wall after the impact"


def test_observer_estimate_is_the_first_order_lag_of_the_true_external_torque():
    r = run("task10_observer_wall")
    tr = r.trajectory
    ideal = analysis.first_order_lag(tr.tau_ext, r.gains.K_I, r.scenario.dt)
    err = np.abs(tr.tau_hat - ideal).max()
    # The observer's explicit Euler integral meets the impact's few-ms spike of tau_ext: measured
    # 1.2 % of the peak estimate there, under 0.5 % elsewhere.
    assert err < 0.05 * np.abs(ideal).max(), worst("tau_hat vs lag(tau_ext)", tr.tau_hat, ideal, tr.t)


def test_observer_error_under_5_percent_after_5_over_k_i_of_constant_contact():
    r = run("task10_observer_wall")
    tr, k_i = r.trajectory, r.gains.K_I[0, 0]
    final = tr.tau_ext[-1]
    drift = np.linalg.norm(tr.tau_ext - final, axis=1) / np.linalg.norm(final)
    constant_from = analysis.settle_time(tr.t, drift, 0.05)  # contact torque within 5 % of its final value
    assert constant_from is not None and constant_from < tr.t[-1] - 5 / k_i, f"contact never constant ({constant_from})"
    after = tr.t >= constant_from + 5.0 / k_i
    rel = np.linalg.norm(tr.tau_hat[after] - tr.tau_ext[after], axis=1) / np.linalg.norm(tr.tau_ext[after], axis=1)
    assert rel.max() < 0.05, f"relative error {rel.max():.3g} at t = {tr.t[after][rel.argmax()]:.3f} s"


def test_observer_spikes_at_contact():
    tr = run("task10_observer_wall").trajectory
    t_c = analysis.contact_time(tr)
    before = np.abs(tr.tau_hat[tr.t < t_c]).max()
    after = np.abs(tr.tau_hat[(tr.t >= t_c) & (tr.t < t_c + 0.3)]).max()
    assert after > 3 * before, f"|tau_hat| {before:.3g} N m before contact, {after:.3g} N m within 0.3 s after"


def test_without_the_wall_the_estimate_stays_small_and_tracks_the_friction():
    wall, free = run("task10_observer_wall").trajectory, run("task10_observer_no_wall")
    tr = free.trajectory
    assert np.abs(tr.tau_contact).max() == 0.0, "contact torque without a wall"
    peak_free, peak_wall = np.abs(tr.tau_hat).max(), np.abs(wall.tau_hat).max()
    assert peak_free < 0.2 * peak_wall, f"peak |tau_hat| {peak_free:.3g} N m without wall vs {peak_wall:.3g} with"
    ideal = analysis.first_order_lag(tr.tau_ext, free.gains.K_I, free.scenario.dt)
    assert np.abs(tr.tau_hat - ideal).max() < 0.05 * peak_wall, worst(
        "tau_hat vs lag(friction)", tr.tau_hat, ideal, tr.t
    )
    assert np.abs(tr.tau_hat[-1]).max() < 1e-2, f"estimate at rest {tr.tau_hat[-1]} N m"


def _noise_rms(r) -> float:
    return analysis.observer_lag_error(r.trajectory, r.gains.K_I, r.scenario.dt)["noise_rms_nm"]


def test_measurement_noise_shows_in_the_estimate_at_task_11_gain():
    noisy, clean = run("task11_observer_noise"), run("task10_observer_wall")
    assert _noise_rms(noisy) > 20 * _noise_rms(clean), (
        f"estimate noise rms {_noise_rms(noisy):.3g} N m with noise vs {_noise_rms(clean):.3g} without"
    )


def test_observer_gain_trades_estimate_noise_against_detection_delay():
    """Task 12: noise rms grows and the detection delay shrinks with K_I (0.05 < 0.2 < 1)."""
    names = ["task12_observer_gain_0_05", "task12_observer_gain_0_2", "task12_observer_gain_1"]
    runs = [run(n) for n in names]
    rms = [_noise_rms(r) for r in runs]
    delay = [analysis.detection_delay(r.trajectory, 0.5) for r in runs]
    table = ", ".join(f"K_I={r.gains.K_I[0, 0]:g}: rms {a:.3g} N m, delay {d} s" for r, a, d in zip(runs, rms, delay))
    assert rms[0] < rms[1] < rms[2], f"noise rms not increasing with K_I: {table}"
    assert None not in delay and delay[0] > delay[1] > delay[2], f"delay not decreasing with K_I: {table}"
