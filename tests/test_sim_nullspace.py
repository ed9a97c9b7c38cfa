"""Nullspace damping (Task 16) and singularity avoidance (Task 17).

M and J for the interference checks come from the generated numpy module
(generated/python/<robot>.py), a separate code path from the C the loop runs.
"""
from __future__ import annotations

import importlib.util

import numpy as np

from sim import analysis
from sim.model import generated_model
from sim.verdicts import AVOIDANCE_M_BOUND, SELF_MOTION_SPEED
from sim_helpers import ROOT, run

WITHOUT, DYNAMIC, STATIC = ("task16_without_nullspace_damping", "task16_with_nullspace_damping",
                            "task16_with_static_nullspace_damping")


def _numpy_model():
    spec = importlib.util.spec_from_file_location("generated_arm3_numpy", ROOT / "generated" / "python" / "arm3.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _tcp_acceleration_of_nullspace_torque(name: str) -> tuple[np.ndarray, object]:
    tr = run(name).trajectory
    mod = _numpy_model()
    jt = mod.jacobian(tr.q)[:, :2, :]
    ddq = np.linalg.solve(mod.mass_matrix(tr.q), tr.tau_nullspace[:, :, None])
    return np.abs(jt @ ddq)[:, :, 0].max(axis=1), tr


def test_dynamically_consistent_nullspace_torque_adds_no_tcp_acceleration_at_any_step():
    acc, tr = _tcp_acceleration_of_nullspace_torque(DYNAMIC)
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


def test_singularity_avoidance_keeps_manipulability_above_its_bound():
    without = run("task17_without_singularity_avoidance")
    with_ = run("task17_with_singularity_avoidance")
    threshold = with_.gains.m_threshold
    low = without.trajectory.manipulability.min()
    assert low < 0.1 * threshold, f"without avoidance m only drops to {low:.3g} (threshold {threshold})"
    kept, at = with_.trajectory.manipulability.min(), with_.trajectory.t[with_.trajectory.manipulability.argmin()]
    assert kept > AVOIDANCE_M_BOUND, (
        f"with avoidance m drops to {kept:.3g} at t = {at:.3f} s (bound {AVOIDANCE_M_BOUND})")
    assert np.all(np.isfinite(with_.trajectory.tau)) and np.abs(with_.trajectory.tau).max() < 100, \
        f"avoidance torque peaks at {np.abs(with_.trajectory.tau).max():.3g} N m"


def test_task17_threshold_is_a_quarter_of_the_exact_manipulabilitys_maximum():
    """m_threshold = 0.0732 in the scenario files: 25 % of max_q m(q) (m does not depend on q1)."""
    r = run("task17_with_singularity_avoidance", duration=0.01)
    model = generated_model(r.scenario.robot)
    q2, q3 = np.meshgrid(np.linspace(-np.pi, np.pi, 721), np.linspace(-np.pi, np.pi, 721))
    grid = np.column_stack([np.zeros(q2.size), q2.ravel(), q3.ravel()])
    m_max = model.manipulability(grid).max()
    assert abs(r.gains.m_threshold - 0.25 * m_max) < 2e-4, f"threshold {r.gains.m_threshold} vs 0.25 * {m_max:.5f}"
