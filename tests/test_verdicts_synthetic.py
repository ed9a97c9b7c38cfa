"""The verdict families on constructed run records (no simulator): each named
tolerance is the one its verdict compares with (moving it across the run's
number flips the verdict), and every number an explanation states is the
constructed run's number or the named constant, not a typed literal."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim import analysis
from sim.verdicts import cartesian, free_motion, joint, observer, response
from sim.verdicts.summary import Context


def _run(
    name="run",
    task=2,
    stated=None,
    q0=(0.0, 0.0, 0.0),
    dt=0.001,
    joint_damping=(1.0, 1.0, 1.0),
    links=(1 / 3, 1 / 3, 1 / 3),
    gains=None,
    **traj,
):
    """A run record with only what the verdicts read; arrays stay as given."""
    trajectory = SimpleNamespace(**traj)
    if "q" in traj:
        trajectory.dof = traj["q"].shape[1]
    scenario = SimpleNamespace(
        name=name,
        task=task,
        report={"stated": stated or {}},
        q0=np.asarray(q0, float),
        dt=dt,
        joint_damping=np.asarray(joint_damping, float),
        robot=SimpleNamespace(links=[SimpleNamespace(length=v) for v in links]),
    )
    return SimpleNamespace(scenario=scenario, gains=SimpleNamespace(**(gains or {})), trajectory=trajectory)


def _ctx(runs=(), model=None):
    return Context({r.scenario.name: r for r in runs}, lambda robot: model)


def _by_what(checks, fragment):
    found = [c for c in checks if fragment in c.what]
    assert len(found) == 1, f"{len(found)} checks mention {fragment!r}: {[c.what for c in checks]}"
    return found[0]


# --- free motion (Tasks 2, 3) -----------------------------------------------------------------------------


def test_task2_settled_angle_tolerance_decides_and_the_reason_states_the_run_error(monkeypatch):
    """A run settled 0.05 deg from the stated angles matches at FINAL_ANGLE_TOL_DEG = 0.1 and differs at
    0.04, with the reason naming 0.05 deg; fails if task_2 compares with another bound or types the number."""
    r = _run(stated={"q_steady_deg": [-90, 0, 0]}, q=np.radians([[-60.0, -30, 20], [-89.95, 0, 0]]))
    assert free_motion.task_2([r], _ctx())[0].verdict == "matches"
    monkeypatch.setattr(free_motion, "FINAL_ANGLE_TOL_DEG", 0.04)
    c = free_motion.task_2([r], _ctx())[0]
    assert c.verdict == "differs"
    assert c.reason == "settled 0.05 deg away from the report's value"


def test_task3_tcp_speed_bound_is_settled_tcp_speed(monkeypatch):
    """A TCP still moving at 5e-4 at t_end is at rest for SETTLED_TCP_SPEED = 1e-3 and not for 4e-4, and the
    reason states 0.0005; fails if the speed check keeps a literal bound."""
    r = _run(
        stated={"x_steady": [0.0, -1.0], "phi_steady_deg": -90, "dx_steady": [0, 0, 0]},
        pose=np.array([[0.0, -1.0, -np.pi / 2]]),
        tcp_velocity=np.array([[0.0, 0.0, 5e-4]]),
    )
    assert free_motion.task_3([r], _ctx())[1].verdict == "matches"
    monkeypatch.setattr(free_motion, "SETTLED_TCP_SPEED", 4e-4)
    c = free_motion.task_3([r], _ctx())[1]
    assert (c.verdict, c.reason) == ("differs", "still moving at 0.0005")


def test_task3_position_tolerance_is_the_shared_final_position_tol(monkeypatch):
    """The TCP 6e-4 m off matches at FINAL_POSITION_TOL_M = 1e-3 and differs at 5e-4 (reason '0.0006 m');
    fails if task_3 does not use the shared settled-position tolerance."""
    r = _run(
        stated={"x_steady": [0.0, -1.0], "phi_steady_deg": -90, "dx_steady": [0, 0, 0]},
        pose=np.array([[6e-4, -1.0, -np.pi / 2]]),
        tcp_velocity=np.zeros((1, 3)),
    )
    assert free_motion.task_3([r], _ctx())[0].verdict == "matches"
    monkeypatch.setattr(free_motion, "FINAL_POSITION_TOL_M", 5e-4)
    c = free_motion.task_3([r], _ctx())[0]
    assert c.verdict == "differs" and c.reason.startswith("TCP 0.0006 m / 0 deg")


def test_task3_phi_tolerance_is_the_shared_final_angle_tol(monkeypatch):
    """phi 0.05 deg off matches at FINAL_ANGLE_TOL_DEG = 0.1 and differs at 0.04 (reason '0.05 deg')."""
    r = _run(
        stated={"x_steady": [0.0, -1.0], "phi_steady_deg": -90, "dx_steady": [0, 0, 0]},
        pose=np.array([[0.0, -1.0, np.radians(-89.95)]]),
        tcp_velocity=np.zeros((1, 3)),
    )
    assert free_motion.task_3([r], _ctx())[0].verdict == "matches"
    monkeypatch.setattr(free_motion, "FINAL_ANGLE_TOL_DEG", 0.04)
    c = free_motion.task_3([r], _ctx())[0]
    assert c.verdict == "differs" and c.reason == "TCP 0 m / 0.05 deg away from the report's value"


# --- joint-space regulation (Tasks 4-7) ---------------------------------------------------------------------


def test_task4_hold_bound(monkeypatch):
    """A 5e-7 rad drift holds for HOLD_BOUND_RAD = 1e-6, not for 4e-7; the reason states 5e-07 rad."""
    r = _run(task=4, stated={"q_steady_deg": [0, 0, 0]}, q=np.array([[0.0, 0, 0], [5e-7, 0, 0]]))
    assert joint.task_4([r], _ctx())[0].verdict == "matches"
    monkeypatch.setattr(joint, "HOLD_BOUND_RAD", 4e-7)
    c = joint.task_4([r], _ctx())[0]
    assert (c.verdict, c.reason) == ("differs", "drifted 5e-07 rad from q0")


def _task5_runs(peak_over, peak_under=4.0):
    """Three Task 5 runs at rest on their target (no crossings), |tau| = 1 N m with one sample at the peak."""
    runs = []
    for name, kind, peak in (
        ("over", "overdamped", peak_over),
        ("under", "underdamped", peak_under),
        ("well", "well_damped", 2.0),
    ):
        tau = np.ones((20, 3))
        tau[3, 0] = peak
        runs.append(
            _run(
                name=name,
                task=5,
                stated={"response": kind},
                t=np.linspace(0.0, 1.9, 20),
                q=np.ones((20, 3)),
                q0=np.zeros(3),
                tau=tau,
                gains={"q_d": np.ones(3), "K_p": 3.0 * np.eye(3), "K_d": 2.0 * np.eye(3)},
            )
        )
    return runs


def test_task5_lower_spikes_compare_the_over_damped_peak_with_the_under_damped_one():
    """An over-damped peak of 3 N m below the under-damped 4 N m matches 'lower torque spikes', one of 5 N m
    differs; the reason states the peaks and the gains. Fails if the comparison is not made or is typed."""
    c = _by_what(joint.task_5(_task5_runs(3.0), _ctx()), "peak |tau|")
    assert c.verdict == "matches" and c.reason.startswith("peak 3 N m at t = 0.3 s, against underdamped")
    c = _by_what(joint.task_5(_task5_runs(5.0), _ctx()), "peak |tau|")
    assert c.verdict == "differs"
    assert c.reason == (
        "peak 5 N m is not below the under-damped run's (underdamped (K_p = 3 I, K_d = 2 I) 4 N m; "
        "well damped (K_p = 3 I, K_d = 2 I) 2 N m)"
    )


def _task6_run(extra_gap=1e-7):
    """Settled where K_p (q_ss - q_d) = -g(q_ss) up to extra_gap rad, 2 deg from q_d in joint 1."""
    g = np.array([20.0, 5.0, 1.0])
    k_p = np.diag([10.0, 10.0, 10.0])
    q_d = np.zeros(3)
    q_ss = q_d - g / 10.0 + [extra_gap, 0, 0]
    model = SimpleNamespace(gravity_torque=lambda q: g)
    r = _run(task=6, q=np.array([q_d, q_ss]), tau=np.ones((2, 3)), gains={"K_p": k_p, "q_d": q_d})
    return r, model, q_ss - q_d


def test_task6_steady_state_error_and_gravity_offset_tolerances(monkeypatch):
    """An error of 11.5 deg that equals -K_p^-1 g up to 1e-7 rad passes; raising STEADY_STATE_ERROR_MIN_DEG
    above the error, or lowering GRAVITY_OFFSET_TOL_RAD below the gap, fails it; the reason states the
    run's error (deg) and gap (rad)."""
    r, model, error = _task6_run()
    ctx = _ctx(model=model)
    assert joint.task_6([r], ctx)[0].verdict == "matches"
    err_deg = np.degrees(np.abs(error).max())
    monkeypatch.setattr(joint, "STEADY_STATE_ERROR_MIN_DEG", err_deg + 0.1)
    c = joint.task_6([r], ctx)[0]
    assert c.verdict == "differs"
    assert c.reason == f"error {err_deg:.3g} deg, gap to K_p^-1 g = 1e-07 rad"
    monkeypatch.setattr(joint, "STEADY_STATE_ERROR_MIN_DEG", 1.0)
    monkeypatch.setattr(joint, "GRAVITY_OFFSET_TOL_RAD", 5e-8)
    assert joint.task_6([r], ctx)[0].verdict == "differs"


def _task6_torque_runs():
    """A 20 s uncompensated run with |tau| = 3 N m in its first 10 s and 0 after, and a 10 s compensated
    run (task 42) with |tau| = 2.5 N m except one 5 N m sample: over the same 10 s the rms is higher
    without compensation (3 vs ~2.5) but over the whole 20 s it is lower (~2.1); the peak is lower (3 vs 5)."""
    r, model, _ = _task6_run()
    t = np.linspace(0.0, 20.0, 201)
    r.trajectory.t, r.trajectory.tau = t, np.where(t[:, None] <= 10.0, 3.0, 0.0) * np.ones((1, 3))
    r.trajectory.q = np.repeat(r.trajectory.q[-1:], t.size, axis=0)
    tc = np.linspace(0.0, 10.0, 101)
    tau = np.full((tc.size, 3), 2.5)
    tau[7, 1] = 5.0
    other = _run(
        name="elsewhere",
        task=42,
        t=tc,
        tau=tau,
        q=np.zeros((tc.size, 3)),
        gains={"K_p": np.diag([7.0, 7.0, 7.0]), "K_d": np.diag([2.0, 2.0, 2.0])},
    )
    return r, other, model


def test_task6_torque_is_compared_over_the_compensated_runs_window_rms_and_peak_apart(monkeypatch):
    """rms over the compensated run's 10 s (3 vs 2.5 N m: matches 'increases'), not over Task 6's 20 s
    (2.12: it would differ); peak apart (3 vs 5 N m: differs); both name the compensated run's task, its
    window and its gains, and state the numbers. Fails if the window is Task 6's own, if rms and peak are
    merged, or if a number or the task is typed."""
    r, other, model = _task6_torque_runs()
    monkeypatch.setattr(joint, "WELL_DAMPED_RUN", "elsewhere")
    checks = joint.task_6([r], _ctx([other], model))
    rms, peak = _by_what(checks, "rms torque"), _by_what(checks, "peak |tau|")
    assert "over Task 42's 10 s window" in rms.what and "(Task 42 gain sets)" in peak.what
    label = "K_p = 7 I, K_d = 2 I"
    rms5 = float(np.sqrt(np.mean(other.trajectory.tau**2)))
    assert rms.ours == {label: [pytest.approx(3.0), pytest.approx(rms5, rel=1e-5)]}
    assert rms.verdict == "matches" and f"{label}: 3 vs {rms5:.3g} N m" in rms.reason
    whole = float(np.sqrt(np.mean(r.trajectory.tau**2)))  # 2.13 N m: below the compensated run's
    assert f"over its whole 20 s: {whole:.3g} N m)" in rms.reason
    assert rms.reason.endswith("'increases torque demands' holds")
    assert peak.ours == {label: [3.0, 5.0]} and peak.verdict == "differs"
    assert f"{label}: 3 vs 5 N m" in peak.reason


def test_task6_instability_reads_the_gravity_destiffening_against_the_gains(monkeypatch):
    """g(q) = [c sin q1, 0, 0] has dg/dq = c cos q1 in (1, 1): its largest destiffening is c (at q1 = 180
    deg, the grid's point); K_p = 7 I is below c = 9, so the check says 'depends on the gains' and names
    7 I as possibly unstable, and the margin at rest is 7 + 9 cos q1(t_end). Fails if the destiffening,
    the posture or the margin is computed elsewhere or typed."""
    r, other, _ = _task6_torque_runs()
    c = 9.0

    def gravity(q):
        q = np.asarray(q)
        return np.stack([c * np.sin(q[..., 0]), 0 * q[..., 0], 0 * q[..., 0]], axis=-1)

    model = SimpleNamespace(gravity_torque=gravity)
    r.gains.K_p = np.diag([7.0, 7.0, 7.0])
    r.trajectory.q[-1] = [0.3, 0.0, 0.0]
    monkeypatch.setattr(joint, "WELL_DAMPED_RUN", "elsewhere")
    chk = _by_what(joint.task_6([r], _ctx([other], model)), "possible instability")
    assert chk.verdict == joint.DEPENDS_ON_GAINS
    assert chk.ours["largest_destiffening"] == pytest.approx(c, rel=1e-6)
    assert abs(chk.ours["at_q_deg"][0]) == pytest.approx(180.0)
    assert chk.ours["rest_margins"] == [pytest.approx(min(7.0, 7.0 + c * np.cos(0.3)), rel=1e-6)]
    assert f"by at most {c:.3g} N m/rad" in chk.reason and "7 I could be unstable" in chk.reason


B = np.array([[9.2847, 3.7196, 1.0597], [3.7196, 3.8167, 0.6974], [1.0597, 0.6974, 1.6838]])


T7_MODEL = SimpleNamespace(mass_matrix=lambda q: np.diag([0.5, 0.2, 0.05]))  # what task_7's overshoot check reads


def _task7_runs(typo=8.82, off_18=0.0, zetas=(0.2, 1.0, 1.8)):
    """Three sqrt-damping runs, K_d = zeta B; the zeta = 1 table has entry (2,2) printed as `typo` and the
    last zeta's entry (2,2) is moved by off_18."""
    runs = []
    for zeta in zetas:
        table = np.round(zeta * B, 2)
        if zeta == 1.0:
            table[1, 1] = typo
        if zeta == zetas[-1]:
            table[1, 1] += off_18
        q = np.linspace([0.0, 0, 0], [1.0, 1, 1], 50)
        runs.append(
            _run(
                name=f"zeta_{zeta}",
                task=7,
                stated={"zeta": zeta, "K_d": table.tolist(), "response": "overdamped"},
                t=np.linspace(0, 1, 50),
                q=q,
                gains={"K_d": zeta * B, "K_p": 10.0 * np.eye(3), "q_d": np.ones(3)},
            )
        )
    return runs


def test_task7_erratum_reason_is_computed_from_the_other_tables():
    """The zeta = 1 table's typo at (2,2) is reported with the printed and the model value, and the zetas
    whose printed tables, scaled to zeta = 1, agree with the model (0.2 and 1.8) with the model entry to the
    tables' decimals; fails if the reason is typed or the scaling ignores zeta."""
    c = _by_what(joint.task_7(_task7_runs(typo=8.82), _ctx(model=T7_MODEL)), "zeta = 1.0: K_d")
    assert c.verdict == "differs"
    assert c.reason == (
        "entry (2,2): report 8.82, model 3.8167 (docs/errata.md erratum 1: a typo; "
        "the zeta = 0.2 and 1.8 tables scale to 3.82)"
    )
    c = _by_what(joint.task_7(_task7_runs(zetas=(0.3, 1.0, 1.7)), _ctx(model=T7_MODEL)), "zeta = 1.0: K_d")
    assert c.reason.endswith("the zeta = 0.3 and 1.7 tables scale to 3.82)")
    c = _by_what(joint.task_7(_task7_runs(typo=5.0, off_18=0.5), _ctx(model=T7_MODEL)), "zeta = 1.0: K_d")
    assert c.reason == (
        "entry (2,2): report 5.00, model 3.8167 (the other zetas' tables do not all confirm the model's value)"
    )


def test_task7_table_tolerance_and_decimals(monkeypatch):
    """An entry 0.008 off agrees within TABLE_TOL = 0.01 and not within 0.005; the check names TABLE_DECIMALS
    decimals; fails if the table comparison or its label keeps literals."""
    runs = _task7_runs(typo=B[1, 1] + 0.008)
    assert _by_what(joint.task_7(runs, _ctx(model=T7_MODEL)), "zeta = 1.0: K_d").verdict == "matches"
    monkeypatch.setattr(joint, "TABLE_TOL", 0.005)
    assert _by_what(joint.task_7(runs, _ctx(model=T7_MODEL)), "zeta = 1.0: K_d").verdict == "differs"
    monkeypatch.setattr(joint, "TABLE_DECIMALS", 3)
    assert "K_d table (3 decimals)" in _by_what(joint.task_7(runs, _ctx(model=T7_MODEL)), "zeta = 1.0: K_d").what


# --- step-response classes (Tasks 5, 7, 9) ------------------------------------------------------------------


def test_oscillation_crossings_and_the_settling_band_in_the_label(monkeypatch):
    """Two crossings oscillate at OSCILLATION_CROSSINGS = 2 and not at 3 (reason: '2 crossing(s)'); the label
    states analysis.SETTLE_BAND as a percentage; fails if classify keeps a literal count or band."""
    r = _run(name="osc", task=5, stated={"response": "underdamped"})
    metric = lambda run: {"crossings": 2, "overshoot_pct": 30.0, "settle_time_s": 1.5}  # noqa: E731
    assert response.classify([r], metric, joint.JOINT_KINDS)[0].verdict == "matches"
    monkeypatch.setattr(response, "OSCILLATION_CROSSINGS", 3)
    c = response.classify([r], metric, joint.JOINT_KINDS)[0]
    assert (c.verdict, c.reason) == ("differs", "2 crossing(s) of the target: it does not oscillate")
    monkeypatch.setattr(analysis, "SETTLE_BAND", 0.05)
    assert "5 % settling s" in response.classify([r], metric, joint.JOINT_KINDS)[0].what


# --- Cartesian impedance (Tasks 8, 9) ----------------------------------------------------------------------


def _task8_run(det_offset, stated_det=-0.1103):
    """A Task 8 run at rest whose det J is the printed matrix's plus det_offset; its target [0, 1.5] is out of
    reach, so det J is compared with the stated value (a reachable target's is undetermined: test_verdicts_runs)."""
    printed = [[-0.5, -0.4455, -0.1125], [-0.0, 0.3289, 0.3138], [1.0, 1.0, 1.0]]
    jac = np.array(printed)
    jac[1, 1] += det_offset / (jac[0, 0] * jac[2, 2] - jac[0, 2] * jac[2, 0])  # det is linear in J[1, 1]
    model = SimpleNamespace(jacobian=lambda q: jac)
    r = _run(
        name="task08_x",
        task=8,
        stated={"det_jacobian": stated_det, "jacobian": printed},
        q=np.zeros((2, 3)),
        tau=np.zeros((2, 3)),
        pose=np.array([[0, 0.5, 0], [0.0, 0.5, 0]]),
        manipulability=np.ones(2),
        gains={"x_d": np.array([0.0, 1.5])},
    )
    return r, model, float(np.linalg.det(jac))


def test_task8_det_tolerance(monkeypatch):
    """det J 3e-4 from the stated value agrees within DET_TOL = 5e-4, not within 2e-4; the reason states our
    det to 4 decimals and the printed matrix's det; fails if either det comparison keeps a literal."""
    r, model, det = _task8_run(3e-4)
    printed_det = float(np.linalg.det(np.array(r.scenario.report["stated"]["jacobian"])))
    assert _by_what(cartesian.task_8([r], _ctx(model=model)), "det J").verdict == "matches"
    monkeypatch.setattr(cartesian, "DET_TOL", 2e-4)
    c = _by_what(cartesian.task_8([r], _ctx(model=model)), "det J")
    assert c.verdict == "differs"
    assert c.reason.startswith(f"ours {det:.4f} at q = ")
    assert f"printed J has det {printed_det:.4f} " in c.reason
    assert "(3x3, rows x y phi)" in c.what


def test_task8_erratum_when_the_stated_det_is_not_its_matrixs(monkeypatch):
    """A stated det 1e-3 from the printed matrix's own det is called out (erratum 2) at DET_TOL = 5e-4 and
    not at 2e-3; fails if that comparison keeps a literal."""
    r, model, _ = _task8_run(0.01, stated_det=-0.1103 + 1e-3)  # ours is 0.01 off: the check differs either way
    what = f"its stated det {-0.1103 + 1e-3} does not match its own matrix"
    assert what in _by_what(cartesian.task_8([r], _ctx(model=model)), "det J").reason
    monkeypatch.setattr(cartesian, "DET_TOL", 2e-3)
    c = _by_what(cartesian.task_8([r], _ctx(model=model)), "det J")
    assert c.verdict == "differs" and what not in c.reason


@pytest.mark.parametrize("f, words", [(0.1, "a tenth"), (0.5, "a half"), (0.25, "a quarter"), (0.3, "0.3 times")])
def test_fraction_words(f, words):
    """Task 9's what-if fraction is written from WHAT_IF_FRICTION_FRACTION: 0.1 reads 'a tenth'."""
    assert cartesian.fraction_words(f) == words


# --- contact and observer (Tasks 10-12) ----------------------------------------------------------------------

DT = 0.01
T = np.arange(1001) * DT
CONTACT = 200  # first row in contact: t = 2.00 s


def _wall_runs(k_i=10.0, estimate_offset=0.0, name="task10_observer_wall"):
    """A wall run: friction 0.2 N m before contact, contact torque [2, 1, 0.5] N m after, tau_hat the exact
    first-order lag of it (plus an offset), x at -0.2 from t = 8.9 s (-0.3 before); and its no-wall run."""
    n = T.size
    friction = np.where(T[:, None] < T[CONTACT], 0.2, 0.0) * np.ones((n, 3))
    contact = np.where(T[:, None] >= T[CONTACT], [2.0, 1.0, 0.5], 0.0)
    k = k_i * np.eye(3)
    tau_hat = analysis.first_order_lag(contact + friction, k, DT) + estimate_offset
    x = np.where(np.arange(n) >= 890, -0.2, -0.3)
    pose = np.column_stack([x, np.zeros(n), np.zeros(n)])
    gains = {"K": 7.0 * np.eye(2), "D": 3.0 * np.eye(2), "K_I": k, "controller": "cartesian_impedance"}
    wall = _run(
        name=name,
        task=10,
        dt=DT,
        stated={"x_steady": -0.2, "contact_time": 2.03},
        t=T,
        pose=pose,
        penetration=np.where(T >= T[CONTACT], 1.5e-3, 0.0),
        tau_hat=tau_hat,
        tau_ext=contact + friction,
        gains=gains,
    )
    free = _run(
        name="task10_observer_no_wall",
        task=10,
        dt=DT,
        joint_damping=[0.5, 0.5, 0.5],
        stated={"x_steady": -0.5, "ratio_to_wall_run": 0.1},
        t=T,
        pose=np.tile([-0.5, 0, 0], (n, 1)),
        tau_hat=np.full((n, 3), 0.5),
        gains=gains,
    )
    same_gains = _run(name="task09_same", task=9, stated={"response": "critically_damped"}, gains=gains)
    return wall, free, same_gains


def _task10(monkeypatch=None, **patch):
    wall, free, nine = _wall_runs()
    for name, value in patch.items():
        monkeypatch.setattr(observer, name, value)
    return observer.task_10([wall, free], _ctx([wall, free, nine]))


@pytest.mark.parametrize(
    "what, constant, value",
    [
        ("x_steady with the wall", "STEADY_WINDOW_S", 2.0),
        ("contact time", "CONTACT_TIME_TOL_S", 0.02),
        ("largest penetration", "PENETRATION_BOUND_M", 1e-3),
        ("before contact vs within", "SPIKE_RATIO", 20.0),
        ("relative estimate error", "SETTLED_ESTIMATE_REL_TOL", 0.005),
    ],
)
def test_task10_each_named_tolerance_decides_its_check(monkeypatch, what, constant, value):
    """The constructed wall run passes each check at the module's value and fails it at `value`: mean x over
    the last 1 s is -0.2 (2 s takes in -0.3), contact 0.03 s before the stated time, penetration 1.5 mm,
    spike about 10x the pre-contact estimate, error e^-5 once settled. Fails if a check keeps a literal."""
    assert _by_what(_task10(), what).verdict == "matches"
    assert _by_what(_task10(monkeypatch, **{constant: value}), what).verdict == "differs"


def test_task10_lag_tolerance(monkeypatch):
    """The exact lag has relative error 0: it passes LAG_REL_TOL and fails a negative one."""
    assert _by_what(_task10(), "first-order lag").verdict == "matches"
    assert _by_what(_task10(monkeypatch, LAG_REL_TOL=-1.0), "first-order lag").verdict == "differs"


def test_task10_texts_state_the_runs_and_the_constants_numbers(monkeypatch):
    """Labels and reasons carry the constants (window, spike window, 5/K_I, bounds) and the run's gains,
    joint friction and settling time; the gains' origin is the other task's run with the same K and D.
    Fails if any of these numbers is typed into the text."""
    checks = _task10(
        monkeypatch,
        STEADY_WINDOW_S=1.5,
        SPIKE_WINDOW_S=0.25,
        SETTLED_TIME_CONSTANTS=4,
        SETTLED_ESTIMATE_REL_TOL=0.07,
        CONTACT_TIME_TOL_S=0.01,
    )
    assert _by_what(checks, "x_steady with the wall").what == "x_steady with the wall (m, mean of the last 1.5 s)"
    assert "within 0.25 s after it" in _by_what(checks, "before contact").what
    steady = _by_what(checks, "relative estimate error")
    assert (
        steady.what == (f"relative estimate error 4/K_I after the contact torque is constant (from {T[CONTACT]:.2f} s)")
        and steady.report == "< 0.07"
    )
    assert _by_what(checks, "largest penetration").report == f"< {observer.PENETRATION_BOUND_M} (our bound)"
    contact = _by_what(checks, "contact time")
    assert contact.reason == (
        "the report does not state Task 10's controller gains, and the contact time is a property of them "
        "(at b = 1 N m s/rad): with ours (K = 7 I, D = 3 I, Task 9's 'critically damped' set) the TCP reaches "
        f"the wall at {T[CONTACT]:.3g} s; the report's run at 2.03 s"
    )
    wall, free, nine = _wall_runs()
    nine.scenario.task, nine.scenario.report["stated"]["response"] = 5, "over_damped"
    contact = _by_what(observer.task_10([wall, free], _ctx([wall, free, nine])), "contact time")
    assert "(K = 7 I, D = 3 I, Task 5's 'over damped' set)" in contact.reason
    contact = _by_what(observer.task_10([wall, free], _ctx([wall, free])), "contact time")
    assert "(K = 7 I, D = 3 I) the TCP" in contact.reason
    ratio = _by_what(checks, "peak |tau_hat| without")
    assert ratio.reason.startswith(
        "ratio 0.25: without the wall the estimate is the joint friction -D dq "
        "(0.5 N m s/rad, not in the observer's model)"
    )


def test_task10_contact_time_with_the_alternative_gains(monkeypatch):
    """The report's contact time (here 2.6 s) is 0.6 s from the headline run's (2.0 s) and 0.1 s from the
    ALTERNATIVE_GAINS_WALL_RUN's (2.5 s, K = 8 I, D = 20 I): 'depends on the gains' at
    CONTACT_TIME_NEAR_FRACTION = 0.1 (0.26 s), 'differs' at 0.03 (0.078 s); the reason names both runs'
    gains and times. Fails if the alternative run is not read, the fraction is a literal, or a time is typed."""
    wall, free, nine = _wall_runs()
    wall.scenario.report["stated"]["contact_time"] = 2.6
    alt, _, _ = _wall_runs(name=observer.ALTERNATIVE_GAINS_WALL_RUN)
    alt.trajectory.penetration = np.where(T >= 2.5 - DT / 2, 1.5e-3, 0.0)
    alt.gains.K, alt.gains.D = 8.0 * np.eye(2), 20.0 * np.eye(2)
    runs = [wall, free, alt]
    checks = observer.task_10(runs, _ctx(runs + [nine]))
    c, other = next(c for c in checks if c.what == "contact time (s)"), _by_what(checks, f"({alt.scenario.name})")
    assert c.verdict == other.verdict == observer.DEPENDS_ON_GAINS
    assert (c.ours, other.ours) == (pytest.approx(2.0), pytest.approx(2.5))
    assert other.what == f"contact time (s) with K = 8 I, D = 20 I ({alt.scenario.name})"
    assert f"with K = 8 I, D = 20 I ({alt.scenario.name}) it reaches the wall at 2.5 s" in c.reason
    assert "the report's timeline is that of gains like K = 8 I, D = 20 I (0.1 s from it, within 10%; " in c.reason
    monkeypatch.setattr(observer, "CONTACT_TIME_NEAR_FRACTION", 0.03)
    assert [c.verdict for c in observer.task_10(runs, _ctx(runs + [nine])) if "contact time" in c.what] == [
        "differs"
    ] * 2


def test_task11_noise_ratio(monkeypatch):
    """Estimate errors of 0.08 and 0.01 N m per joint (rms ratio 8) count as noisy at NOISE_RATIO = 5 and not
    at 10; the label names the noise-free run's task. Fails if the ratio is a literal."""
    clean, _, _ = _wall_runs(estimate_offset=0.01)
    noisy, _, _ = _wall_runs(estimate_offset=0.08, name="task11_noisy")
    noisy.scenario.task, clean.scenario.task = 11, 99
    c = observer.task_11([noisy], _ctx([clean]))[0]
    assert c.verdict == "matches" and "with noise vs Task 99 without" in c.what
    assert c.ours[0] == pytest.approx(8 * c.ours[1], rel=1e-5)
    monkeypatch.setattr(observer, "NOISE_RATIO", 10.0)
    assert observer.task_11([noisy], _ctx([clean]))[0].verdict == "differs"


def test_task12_detection_fraction_sets_level_label_and_ideal_delay(monkeypatch):
    """At DETECTION_FRACTION = 0.75 the label reads '75%' and 'ideal ln4/K_I', and each ideal delay is
    ln(4)/K_I; fails if the fraction or ln2 stays typed anywhere in Task 12."""
    runs = [_wall_runs(k_i=k, name=f"task12_{k}")[0] for k in (1.0, 5.0, 20.0)]
    monkeypatch.setattr(observer, "DETECTION_FRACTION", 0.75)
    c = observer.task_12(runs, _ctx())[1]
    assert c.what == "per K_I: detection delay to 75% of the contact torque (s) (ideal ln4/K_I)"
    for k, (_, ideal) in c.ours.items():
        assert ideal == pytest.approx(math.log(4.0) / k, rel=1e-5)
    monkeypatch.setattr(observer, "DETECTION_FRACTION", 0.5)
    assert "(ideal ln2/K_I)" in observer.task_12(runs, _ctx())[1].what


@pytest.mark.parametrize(
    "matrix, text",
    [(np.zeros((2, 2)), "0"), (5.0 * np.eye(2), "5 I"), (np.diag([1.0, 2.0]), "[[1.0, 0.0], [0.0, 2.0]]")],
)
def test_gain_text(matrix, text):
    """A gain reads '0', 'c I' or its rows: a non-scalar gain is never written as if it were c I."""
    from sim.verdicts.runs import gain_text

    assert gain_text(matrix) == text
