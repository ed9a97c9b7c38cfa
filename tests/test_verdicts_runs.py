"""The nullspace (Task 16) and singularity (Task 17) verdicts on the report's
own runs (each a few ms in the C loop): every named tolerance is the one its
check compares with, and the explanations state the runs' numbers, recomputed
here from the trajectories and the scenario files."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from sim_helpers import run

from sim import analysis
from sim.model import generated_model
from sim.verdicts import cartesian, nullspace, singularity
from sim.verdicts.check import FAILS_OUR_BOUND, NO_CLAIM
from sim.verdicts.summary import Context

TASK16 = (
    "task16_without_nullspace_damping",
    "task16_with_nullspace_damping",
    "task16_with_static_nullspace_damping",
    "task16_operational_space_damped",
    "task16_operational_space_undamped",
)
TASK17 = (
    "task17_without_singularity_avoidance",
    "task17_with_singularity_avoidance",
    "task17_exact_measure_without_avoidance",
    "task17_exact_measure_with_avoidance",
)


def _checks(fn, runs):
    return fn(runs, Context({r.scenario.name: r for r in runs}, generated_model))


def _one(checks, fragment):
    found = [c for c in checks if fragment in c.what]
    assert len(found) == 1, f"{len(found)} checks mention {fragment!r}"
    return found[0]


def _verdicts(checks, fragment):
    return [c.verdict for c in checks if fragment in c.what]


@pytest.fixture(scope="module")
def task16():
    return [run(name) for name in TASK16]


@pytest.fixture(scope="module")
def task17():
    return [run(name) for name in TASK17]


@pytest.mark.parametrize(
    "fragment, constant, value, before, after",
    [
        # dynamic projectors' |J M^-1 N tau_0| is ~1e-13 m/s^2: below NO_INTERFERENCE_ACC, above 1e-16
        ("max |J M^-1", "NO_INTERFERENCE_ACC", 1e-16, ["matches"] * 3, ["differs", "matches", "differs"]),
        # the static projector's is ~4 m/s^2: above INTERFERENCE_ACC, below 1e3
        ("max |J M^-1", "INTERFERENCE_ACC", 1e3, ["matches"] * 3, ["matches", "differs", "matches"]),
        # TCP path differences 0.16, 0.16 and 0.004 m: all above 1 mm, all below 0.2 m
        ("largest TCP path difference", "TASK16_TCP_BOUND", 0.2, ["differs"] * 3, ["matches"] * 3),
        # damping settles the self-motion sooner; at 100 rad/s every run is "settled" at t = 0
        ("self-motion settles", "SELF_MOTION_SPEED", 100.0, ["matches"] * 3, ["differs"] * 3),
        # the joints end 143 deg from q_d: outside 0.1 deg, inside 180 deg
        ("joint angles at t_end", "FINAL_ANGLE_TOL_DEG", 180.0, ["differs"], ["matches"]),
    ],
)
def test_task16_named_tolerances_decide_the_checks(monkeypatch, task16, fragment, constant, value, before, after):
    """Moving one of nullspace's constants across the runs' numbers flips exactly the checks that use it;
    fails if a check compares with a literal or with another constant."""
    assert _verdicts(_checks(nullspace.task_16, task16), fragment) == before
    monkeypatch.setattr(nullspace, constant, value)
    assert _verdicts(_checks(nullspace.task_16, task16), fragment) == after


@pytest.mark.parametrize("d_null", [5, 3], ids=["report_runs", "d_null_3"])
def test_task16_reasons_state_the_runs_gap_and_gains(task16, d_null):
    """The TCP-gap reasons give the largest pose distance between the paired runs and its time, recomputed
    here from the poses, for the report's runs and for damped runs with D_null = 3 (other gaps, other
    times); the operational-space label names the runs' D_null. Fails if a number there is typed or comes
    from another run."""
    damped = {name: run(name, controller={"D_null": d_null}) for name in (TASK16[1], TASK16[3])}
    runs = [damped.get(r.scenario.name, r) for r in task16]
    by_name = {r.scenario.name: r for r in runs}
    checks = _checks(nullspace.task_16, runs)
    for name, with_, without in (
        ("_with_nullspace_damping", TASK16[1], TASK16[0]),
        ("operational-space law", TASK16[3], TASK16[4]),
    ):
        a, b = by_name[with_].trajectory, by_name[without].trajectory
        gap = np.linalg.norm(a.pose[:, :2] - b.pose[:, :2], axis=1)
        c = _one(checks, f"{name}: largest TCP path difference")
        assert c.ours == [pytest.approx(gap.max(), rel=1e-5), pytest.approx(a.t[gap.argmax()])]
        digits = 0 if "with_" in name else 1
        assert c.reason.startswith(f"{gap.max() * 1e3:.{digits}f} mm at t = {a.t[gap.argmax()]:.2f} s")
    assert f"D_null = {d_null} I vs 0 (m, at t s)" in _one(checks, "operational-space law: largest").what


@pytest.mark.parametrize(
    "fragment, constant, value",
    [
        ("with avoidance: min m_kin", "REPORT_AVOIDANCE_M_FRACTION", 0.9),  # min m_kin 0.0227 vs 0.9 x 1/36
        ("min exact m with avoidance", "AVOIDANCE_M_BOUND", 0.04),  # min exact m 0.0383
        ("final TCP error", "FINAL_POSITION_TOL_M", 1e-6),  # final TCP error 1.9e-5 m
    ],
)
def test_task17_named_tolerances_decide_the_checks(monkeypatch, task17, fragment, constant, value):
    """The report gives Task 17's code and no results: each check is 'no claim in the report' while our run
    meets our bound, and 'fails our bound' once one of singularity's constants is moved past the run's number;
    fails if the check compares with a literal or claims a match with a result the report does not give."""
    assert _one(_checks(singularity.task_17, task17), fragment).verdict == NO_CLAIM
    monkeypatch.setattr(singularity, constant, value)
    assert _one(_checks(singularity.task_17, task17), fragment).verdict == FAILS_OUR_BOUND


def test_task17_says_no_claim_and_what_our_scenario_shows(task17):
    """Every Task 17 check is "no claim in the report", its report column says why, its reason what our run shows,
    with the run's numbers: the with-avoidance minimum of m_kin recomputed here from q and the link lengths,
    and the with-avoidance run's k_s. Fails if a check says 'matches' or a number is typed."""
    checks = _checks(singularity.task_17, task17)
    assert {c.verdict for c in checks} == {NO_CLAIM}
    assert all(c.report == singularity.NO_RESULTS and c.reason.startswith("our scenario shows: ") for c in checks)
    with_ = task17[1]
    links = with_.scenario.robot.links
    m_kin = float((links[0].length * links[1].length * np.abs(np.sin(with_.trajectory.q[:, 1]))).min())
    reason = _one(checks, "with avoidance: min m_kin").reason
    assert f"with avoidance (k_s = {with_.gains.k_s:g}) m_kin stays at or above {m_kin:.3g} m^2" in reason


@pytest.mark.parametrize("k_s", [None, 3e-4], ids=["report_runs", "weaker_avoidance"])
def test_task17_reasons_state_the_runs_measure_and_bound(monkeypatch, task17, k_s):
    """m_kin = l1 l2 |sin q2| recomputed from the with-avoidance run's q and the robot's link lengths, and the
    bound REPORT_AVOIDANCE_M_FRACTION x m_threshold, are the numbers the reason states; the exact measure's
    minimum is the one the other reason states; for the report's runs and for both with-avoidance runs at a
    weaker k_s (other minima). Fails if a reason's number is typed or from another run."""
    if k_s is not None:
        task17 = [run(r.scenario.name, controller={"k_s": k_s}) if "with_" in r.scenario.name else r for r in task17]
    with_, exact = task17[1], task17[3]
    links = with_.scenario.robot.links
    l1l2 = links[0].length * links[1].length
    m_kin = float((l1l2 * np.abs(np.sin(with_.trajectory.q[:, 1]))).min())
    monkeypatch.setattr(singularity, "REPORT_AVOIDANCE_M_FRACTION", 0.9)
    monkeypatch.setattr(singularity, "AVOIDANCE_M_BOUND", 0.04)
    checks = _checks(singularity.task_17, task17)
    shows = "our scenario shows: "
    assert (
        _one(checks, "with avoidance: min m_kin").reason
        == f"{shows}m_kin drops to {m_kin:.3g} (bound {0.9 * with_.gains.m_threshold:.3g})"
    )
    assert "vs our bound 0.9 x threshold" in _one(checks, "with avoidance: min m_kin").what
    assert _one(checks, "min exact m with avoidance").what.endswith("(bound 0.04)")
    assert (
        _one(checks, "min exact m with avoidance").reason
        == f"{shows}m drops to {exact.trajectory.manipulability.min():.3g}"
    )


def test_task17_threshold_label_is_the_runs_threshold_over_l1_l2(task17):
    """The label states the with-avoidance run's m_threshold in units of l1 l2: 0.25 for the scenario's
    1/36 m^2, 0.3 when the run's threshold is 0.3 l1 l2. Fails if '0.25' is typed into the label."""
    assert "vs threshold 0.25 l1 l2;" in _checks(singularity.task_17, task17)[0].what
    with_ = task17[1]
    links = with_.scenario.robot.links
    moved = dataclasses.replace(
        with_, gains=dataclasses.replace(with_.gains, m_threshold=float(0.3 * links[0].length * links[1].length))
    )
    runs = [moved if r is with_ else r for r in task17]
    assert "vs threshold 0.3 l1 l2;" in _checks(singularity.task_17, runs)[0].what


TASK9 = ("task09_impedance_critically_damped", "task09_impedance_oscillatory", "task09_impedance_overdamped")


@pytest.mark.parametrize("fraction, words", [(0.1, "a tenth"), (0.2, "a fifth")])  # 3 and 5 crossings
def test_task9_what_if_runs_the_named_friction_fraction(monkeypatch, fraction, words):
    """When the 'oscillatory' gains do not oscillate, the what-if reruns them with WHAT_IF_FRICTION_FRACTION
    of the joint friction: the reason names the fraction in words and the crossings of that run, simulated
    here independently. Fails if the fraction or the crossing count is typed."""
    monkeypatch.setattr(cartesian, "WHAT_IF_FRICTION_FRACTION", fraction)
    osc = _one(_checks(cartesian.task_9, [run(name) for name in TASK9]), ": oscillatory (")
    light = run(TASK9[1], joint_damping=(fraction * run(TASK9[1]).scenario.joint_damping).tolist())
    swings = analysis.tcp_step_response(light.trajectory, light.gains.x_d)["crossings"]
    assert osc.verdict == "differs"
    assert osc.reason.endswith(f"with {words} of it the same gains cross the target {swings} times")
