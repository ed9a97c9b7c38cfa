"""Nullspace damping (Task 16) and singularity avoidance (Task 17).

M and J for the interference checks come from the generated numpy module
(generated/python/<robot>.py), a separate code path from the C the loop runs.
"""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import numpy_module, run

from sim import analysis
from sim.model import generated_model
from sim.verdicts import AVOIDANCE_M_BOUND, REPORT_AVOIDANCE_M_FRACTION, SELF_MOTION_SPEED

WITHOUT, DYNAMIC, STATIC = (
    "task16_without_nullspace_damping",
    "task16_with_nullspace_damping",
    "task16_with_static_nullspace_damping",
)


def _tcp_acceleration_of_nullspace_torque(name: str) -> tuple[np.ndarray, object]:
    tr = run(name).trajectory
    mod = numpy_module()
    jt = mod.jacobian(tr.q)[:, :2, :]
    ddq = np.linalg.solve(mod.mass_matrix(tr.q), tr.tau_nullspace[:, :, None])
    return np.abs(jt @ ddq)[:, :, 0].max(axis=1), tr


OSC_DAMPED, OSC_UNDAMPED = "task16_operational_space_damped", "task16_operational_space_undamped"


@pytest.mark.parametrize("name", [DYNAMIC, OSC_DAMPED], ids=["report_law", "operational_space_law"])
def test_dynamically_consistent_nullspace_torque_adds_no_tcp_acceleration_at_any_step(name):
    acc, tr = _tcp_acceleration_of_nullspace_torque(name)
    assert np.abs(tr.tau_nullspace).max() > 1.0, "the nullspace torque is not exercised (max |N tau_0| < 1 N m)"
    k = acc.argmax()
    assert acc.max() < 1e-10, f"|J M^-1 N tau_0| = {acc[k]:.3g} m/s^2 at t = {tr.t[k]:.3f} s (step {k})"


def test_static_projector_accelerates_the_tcp():
    static, tr = _tcp_acceleration_of_nullspace_torque(STATIC)
    dynamic, _ = _tcp_acceleration_of_nullspace_torque(DYNAMIC)
    assert static.max() > 1e-3, f"static projector's TCP acceleration only {static.max():.3g} m/s^2"
    assert static.max() > 1e6 * dynamic.max(), f"static {static.max():.3g} vs dynamic {dynamic.max():.3g} m/s^2"


def test_nullspace_damping_settles_the_self_motion_sooner():
    model = generated_model(run(WITHOUT).scenario.robot)
    settle = {}
    for name in (WITHOUT, DYNAMIC, STATIC):
        tr = run(name).trajectory
        settle[name] = analysis.last_time_above(tr.t, analysis.self_motion_speed(tr, model), SELF_MOTION_SPEED)
    assert settle[DYNAMIC] < 0.75 * settle[WITHOUT], f"self-motion settles at {settle} s"
    assert settle[STATIC] < 0.75 * settle[WITHOUT], f"self-motion settles at {settle} s"


def _growth_exponent(t: np.ndarray, d: np.ndarray, t1: float, t2: float) -> float:
    i, j = np.searchsorted(t, t1), np.searchsorted(t, t2)
    return float(np.log(d[j] / d[i]) / np.log(t[j] / t[i]))


def test_tcp_path_changes_only_through_velocity_coupling_with_the_dynamic_projector():
    """Both runs start at rest, where tau_0 = -N D dq = 0. The dynamically consistent
    torque moves q by O(t^3) but reaches the TCP only through the changed velocity,
    one order of t later; the static projector's torque moves the TCP directly,
    at the joints' order. (Over the whole 1.6 m transient that coupling still adds
    up to cm: see summary.json, Task 16.)"""
    base = run(WITHOUT).trajectory
    orders = {}
    for name in (DYNAMIC, STATIC):
        tr = run(name).trajectory
        dq_ = np.abs(tr.q - base.q).max(axis=1)
        dx_ = np.linalg.norm(tr.pose[:, :2] - base.pose[:, :2], axis=1)
        orders[name] = (_growth_exponent(tr.t, dq_, 0.005, 0.01), _growth_exponent(tr.t, dx_, 0.005, 0.01))
    joint, tcp = orders[DYNAMIC]
    assert tcp > joint + 0.7, f"dynamic projector: TCP difference grows as t^{tcp:.2f}, joints as t^{joint:.2f}"
    joint_s, tcp_s = orders[STATIC]
    assert abs(tcp_s - joint_s) < 0.5, f"static projector: TCP t^{tcp_s:.2f} vs joints t^{joint_s:.2f}"


def test_erratum_12_task16_tcp_paths_with_and_without_nullspace_damping_differ_by_centimetres():
    """The report: damping 'without interfering with the desired objectives'. Each
    instant, yes (test above); over its 1.6 m transient, the TCP paths part by cm."""
    base, damped = run(WITHOUT).trajectory, run(DYNAMIC).trajectory
    diff = np.linalg.norm(damped.pose[:, :2] - base.pose[:, :2], axis=1)
    k = diff.argmax()
    assert diff[k] > 0.05, f"TCP paths differ by only {diff[k] * 1e3:.2f} mm (at t = {damped.t[k]:.2f} s)"
    end = np.linalg.norm(damped.pose[-1, :2] - base.pose[-1, :2])
    assert end < 1e-3, f"both runs should still end at x_d; their TCPs end {end * 1e3:.2f} mm apart"


def test_erratum_13_task16_joints_settle_away_from_q_d_with_the_tcp_at_x_d():
    """The report: 'the joint angles converge smoothly to their desired values'. The
    TCP reaches x_d = FK(q_d) and the self-motion stops, but at another point of the
    self-motion manifold: nothing in the law pulls the free joint DOF to q_d."""
    r = run(DYNAMIC)
    tr, model = r.trajectory, generated_model(r.scenario.robot)
    tcp = np.linalg.norm(tr.pose[-1, :2] - r.gains.x_d)
    assert tcp < 1e-3, f"the TCP should end at x_d; it ends {tcp * 1e3:.2f} mm away"
    assert np.abs(tr.dq[-1]).max() < SELF_MOTION_SPEED, f"joints still moving at t_end: dq = {tr.dq[-1]}"
    assert analysis.self_motion_speed(tr, model)[-1] < SELF_MOTION_SPEED, "the self-motion has not settled"
    err = np.degrees(np.abs(np.angle(np.exp(1j * (tr.q[-1] - r.gains.q_d)))))
    assert err.max() > 10.0, f"joints end within {err.max():.2f} deg of q_d; the report's claim would hold"


def _osc_tcp_gap(dt: float) -> float:
    """Largest TCP distance between the operational-space runs with and without
    D_null, compared at the millisecond grid both dt share."""
    every = int(round(1e-3 / dt))
    a, b = run(OSC_DAMPED, dt=dt).trajectory, run(OSC_UNDAMPED, dt=dt).trajectory
    return float(np.linalg.norm(a.pose[::every, :2] - b.pose[::every, :2], axis=1).max())


def test_operational_space_law_leaves_only_the_torque_holds_first_order_tcp_difference():
    """Decoupled in continuous time, the law's runs with and without D_null part only
    by holding the torque over a step: the gap halves with dt, and at 1 ms it is
    far below the report's law's 156 mm (erratum 12)."""
    gap_1, gap_half = _osc_tcp_gap(1e-3), _osc_tcp_gap(5e-4)
    assert 1.7 < gap_1 / gap_half < 2.3, (
        f"TCP gap {gap_1 * 1e3:.3f} mm at 1 ms, {gap_half * 1e3:.3f} mm at 0.5 ms: "
        f"ratio {gap_1 / gap_half:.2f}, expected ~2 (first order in dt)"
    )
    base, damped = run(WITHOUT).trajectory, run(DYNAMIC).trajectory
    report_gap = np.linalg.norm(damped.pose[:, :2] - base.pose[:, :2], axis=1).max()
    assert gap_1 < report_gap / 20, (
        f"operational space {gap_1 * 1e3:.2f} mm vs the report's law {report_gap * 1e3:.1f} mm"
    )
    end = np.linalg.norm(run(OSC_DAMPED).trajectory.pose[-1, :2] - run(OSC_DAMPED).gains.x_d)
    assert end < 1e-6, f"the operational-space run ends {end * 1e3:.4f} mm from x_d"


REPORT_WITH, REPORT_WITHOUT = "task17_with_singularity_avoidance", "task17_without_singularity_avoidance"
EXACT_WITH, EXACT_WITHOUT = "task17_exact_measure_with_avoidance", "task17_exact_measure_without_avoidance"


def _q2_deg(tr) -> np.ndarray:
    """q2 wrapped to (-180, 180] deg (m_kin = l1 l2 |sin q2| vanishes at 0 and 180)."""
    return np.degrees(np.angle(np.exp(1j * tr.q[:, 1])))


def _l1_l2(r) -> float:
    links = r.scenario.robot.links
    return float(links[0].length * links[1].length)


def test_task17_report_threshold_is_a_quarter_of_l1_l2_in_both_runs():
    for name in (REPORT_WITH, REPORT_WITHOUT):
        r = run(name, duration=0.01)
        assert r.gains.controller == "complete_control_report", f"{name}: controller {r.gains.controller}"
        want = 0.25 * _l1_l2(r)
        assert abs(r.gains.m_threshold - want) < 1e-15, (
            f"{name}: threshold {r.gains.m_threshold!r} vs 0.25 l1 l2 {want!r}"
        )


def test_without_report_avoidance_q2_passes_through_zero_and_m_kin_drops_below_threshold():
    r = run(REPORT_WITHOUT)
    tr, threshold = r.trajectory, r.gains.m_threshold
    assert r.gains.k_s == 0.0, f"reference run has k_s = {r.gains.k_s}"
    q2 = _q2_deg(tr)
    assert np.any(np.sign(q2) != np.sign(q2[0])), f"q2 stays on one side: from {q2[0]:.2f} to {q2[-1]:.2f} deg"
    low = tr.manipulability_report.min()
    assert low < 0.1 * threshold, f"m_kin only drops to {low:.3g} m^2 (threshold {threshold:.4g})"
    assert tr.manipulability_report[-1] < threshold, (
        f"at rest m_kin = {tr.manipulability_report[-1]:.3g} is above the threshold {threshold:.4g}"
    )


def test_report_avoidance_keeps_m_kin_above_half_the_threshold_and_q2_on_its_side():
    r = run(REPORT_WITH)
    tr = r.trajectory
    bound = REPORT_AVOIDANCE_M_FRACTION * r.gains.m_threshold
    k = tr.manipulability_report.argmin()
    assert tr.manipulability_report[k] >= bound, (
        f"m_kin drops to {tr.manipulability_report[k]:.4g} m^2 at t = {tr.t[k]:.3f} s (bound {bound:.4g})"
    )
    q2 = _q2_deg(tr)
    q2_bound = np.degrees(np.arcsin(bound / _l1_l2(r)))
    j = np.abs(q2).argmin()
    assert np.all(np.sign(q2) == np.sign(q2[0])), f"q2 changes sign (from {q2[0]:.2f} deg)"
    assert abs(q2[j]) > q2_bound, f"|q2| = {abs(q2[j]):.3g} deg at t = {tr.t[j]:.3f} s (bound {q2_bound:.3g} deg)"
    err = np.linalg.norm(tr.pose[-1, :2] - r.gains.x_d)
    assert err < 1e-3, f"the TCP ends {err:.3g} m from x_d: avoidance disturbs the task"
    assert np.all(np.isfinite(tr.tau)) and np.abs(tr.tau).max() < 100, f"torque peaks at {np.abs(tr.tau).max():.3g} N m"


def test_report_avoidance_with_a_tenth_of_k_s_misses_the_bound():
    """The bound discriminates: k_s = 1e-4 (the YAML's comment) lets m_kin below half the threshold."""
    r = run(REPORT_WITH, controller={"k_s": 1e-4})
    bound = REPORT_AVOIDANCE_M_FRACTION * r.gains.m_threshold
    low = r.trajectory.manipulability_report.min()
    assert r.gains.k_s == 1e-4 and low < bound, f"k_s = {r.gains.k_s}: m_kin min {low:.4g} (bound {bound:.4g})"


def test_complete_control_report_in_the_loop_equals_the_generated_numpy_law():
    """The C loop dispatches to complete_control_report: its torques, with avoidance active
    on some rows, equal the generated numpy module's law on the same measurements."""
    r = run(REPORT_WITH)
    tr, g = r.trajectory, r.gains
    active = tr.manipulability_report < g.m_threshold
    assert active.sum() > 10, f"avoidance active on only {active.sum()} rows"
    want = numpy_module().complete_control_report(
        tr.q_meas, tr.dq_meas, g.x_d, g.K, g.D, g.D_null, g.k_s, g.m_threshold, g.eps, g.lam
    )
    diff = np.abs(tr.tau - want)
    k, i = np.unravel_index(diff.argmax(), diff.shape)
    assert diff.max() < 1e-9 * max(1.0, np.abs(want).max()), (
        f"tau[{k}, {i}] = {tr.tau[k, i]:.12g} (C loop) vs {want[k, i]:.12g} (numpy) at t = {tr.t[k]:.3f} s"
    )


def test_exact_measure_avoidance_keeps_exact_manipulability_above_its_bound():
    without = run(EXACT_WITHOUT)
    with_ = run(EXACT_WITH)
    threshold = with_.gains.m_threshold
    low = without.trajectory.manipulability.min()
    assert low < 0.1 * threshold, f"without avoidance m only drops to {low:.3g} (threshold {threshold})"
    kept, at = with_.trajectory.manipulability.min(), with_.trajectory.t[with_.trajectory.manipulability.argmin()]
    assert kept > AVOIDANCE_M_BOUND, (
        f"with avoidance m drops to {kept:.3g} at t = {at:.3f} s (bound {AVOIDANCE_M_BOUND})"
    )
    assert np.all(np.isfinite(with_.trajectory.tau)) and np.abs(with_.trajectory.tau).max() < 100, (
        f"avoidance torque peaks at {np.abs(with_.trajectory.tau).max():.3g} N m"
    )


def test_exact_measure_threshold_is_a_quarter_of_the_exact_manipulabilitys_maximum():
    """m_threshold = 0.0732 in the exact-measure files: 25 % of max_q m(q) (m does not depend on q1)."""
    r = run(EXACT_WITH, duration=0.01)
    model = generated_model(r.scenario.robot)
    q2, q3 = np.meshgrid(np.linspace(-np.pi, np.pi, 721), np.linspace(-np.pi, np.pi, 721))
    grid = np.column_stack([np.zeros(q2.size), q2.ravel(), q3.ravel()])
    m_max = model.manipulability(grid).max()
    assert abs(r.gains.m_threshold - 0.25 * m_max) < 2e-4, f"threshold {r.gains.m_threshold} vs 0.25 * {m_max:.5f}"
