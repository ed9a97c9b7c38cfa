"""The friction verdicts on constructed inputs (no simulator): where a claim holds among the b
values run, how a task's checks line up across b, when a task counts as moving with b, what the
report's free fall says about its b, and the two new checks (Task 2's settling, Task 3's peak)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from sim.verdicts import friction as fv
from sim.verdicts.summary import task_verdict

B = (0.0, 0.1, 1.0)


@pytest.mark.parametrize(
    "b_values, holds, kind, holds_for, interval",
    [
        # monotone: holds at the small b, fails above -> b <= the largest b that holds
        (B, (True, True, False), fv.DEPENDS, "b <= 0.1", (0.0, 0.1)),
        # monotone the other way -> b >= the smallest b that holds
        (B, (False, False, True), fv.DEPENDS, "b >= 1", (1.0, 1.0)),
        # the order of the b values given does not matter: they are sorted first
        ((1.0, 0.0, 0.1), (False, True, True), fv.DEPENDS, "b <= 0.1", (0.0, 0.1)),
        # an interval inside the b values run
        ((0.0, 0.1, 1.0, 3.0, 10.0), (False, False, True, True, False), fv.DEPENDS, "1 <= b <= 3", (1.0, 3.0)),
        # not monotone: no interval, the b values listed
        (B, (True, False, True), fv.DEPENDS, "b in {0, 1}", None),
        ((0.0, 0.1, 1.0, 3.0), (False, True, False, True), fv.DEPENDS, "b in {0.1, 3}", None),
        (B, (True, True, True), fv.HOLDS_EVERY, "every b", (0.0, 1.0)),
        (B, (False, False, False), fv.FAILS_EVERY, "no b", None),
        # a b where the check was not evaluated is left out of the reading
        (B, (True, None, False), fv.DEPENDS, "b <= 0", (0.0, 0.0)),
        (B, (None, None, None), fv.NOT_EVALUATED, "", None),
    ],
)
def test_reading_says_where_a_claim_holds_among_the_b_run(b_values, holds, kind, holds_for, interval):
    """reading() gives the friction verdict, the "holds for" text and the interval of b: fails when the
    prefix/suffix cases are swapped, when the b values are not sorted first, when a non-interval is
    read as an interval, or when all-hold / none-hold are not told apart from "depends"."""
    r = fv.reading(b_values, holds)
    assert (r.kind, r.holds_for) == (kind, holds_for), r
    assert (None if r.low is None else (r.low, r.high)) == interval, r


def test_reading_reason_names_the_b_where_it_fails_and_the_headline():
    """The reason of a "depends" reading states where it holds and every b where it differs."""
    r = fv.reading(B, (True, True, False))
    text = fv.reading_reason(r, B, ["matches", "matches", "differs"])
    assert "holds for b <= 0.1" in text and "differs at b = 1" in text and "(0, 0.1, 1)" in text, text
    r = fv.reading(B, (True, False, True))
    assert "not an interval" in fv.reading_reason(r, B, ["matches", "differs", "matches"])


def _summary(*checks):
    return {"checks": [{"what": w, "ours": o, "report": "r", "verdict": v, "reason": f"why {w}"} for w, o, v in checks]}


def test_friction_part_lines_up_checks_whose_text_names_a_time_of_the_run():
    """A check whose text holds a number of the run ("from 5.32 s" / "from 9.17 s") is one claim across
    b; a check present at one b only is "not evaluated" at the others; fails if checks are matched by
    their full text or their position."""
    summaries = [
        _summary(("ratio", 0.001, "matches"), ("error after the torque is constant (from 5.32 s)", 0.006, "matches")),
        _summary(("ratio", 0.03, "matches")),
        _summary(("ratio", 0.16, "differs"), ("error after the torque is constant (from 9.17 s)", 0.003, "matches")),
    ]
    part = fv.friction_part(10, B, summaries, 1.0, "test")
    assert [c["what"] for c in part["claims"]] == ["ratio", "error after the torque is constant (from 5.32 s)"]
    ratio, error = part["claims"]
    assert ratio["ours"] == [0.001, 0.03, 0.16] and ratio["holds_for"] == "b <= 0.1", ratio
    assert ratio["reasons"] == ["why ratio"] * 3
    assert "the headline run (b = 1): differs" in ratio["reason"]
    assert error["verdicts"] == ["matches", None, "matches"] and error["friction_verdict"] == fv.HOLDS_EVERY
    assert "not evaluated at b = 0.1" in error["reason"], error["reason"]


def test_friction_part_keeps_other_verdict_kinds_as_they_are():
    """A check of another kind (e.g. "undetermined by the task") at every b reads "<kind> at every b";
    mixed with "matches" it depends on b, with each b's kind in the reason."""
    same = [_summary(("det J", v, "undetermined by the task")) for v in (0.07, -0.03, 0.08)]
    assert (
        fv.friction_part(8, B, same, 1.0, "")["claims"][0]["friction_verdict"] == "undetermined by the task at every b"
    )
    mixed = [_summary(("det J", 0.1, k)) for k in ("undetermined by the task", "matches", "matches")]
    c = fv.friction_part(8, B, mixed, 1.0, "")["claims"][0]
    assert c["friction_verdict"] == fv.DEPENDS and "b = 0: undetermined by the task" in c["reason"], c


@pytest.mark.parametrize(
    "values, verdicts, moves",
    [
        ((1.0, 1.02, 1.04), ("matches",) * 3, False),  # 4 % of its size: below KEY_NUMBER_MOVE
        ((1.0, 1.03, 1.06), ("matches",) * 3, True),  # 6 %: above
        ((2e-14, 0.0, 9e-14), ("matches",) * 3, False),  # rounding level on every side
        ((None, None, 19.3), ("differs", "differs", "matches"), True),  # reached at one b only; verdict moves
        ((None, 3.0, 3.0), ("matches",) * 3, True),  # reached at some b only, same verdict
        ((5.0, 5.0, 5.0), ("matches", "differs", "matches"), True),  # the verdict alone moves
    ],
)
def test_movement_counts_a_task_as_moving_by_its_verdicts_or_its_numbers(values, verdicts, moves):
    """movement() keeps a task in the sweep when a verdict changes with b or a number moves by more than
    KEY_NUMBER_MOVE of its size (None against a number: moved; below ROUNDING_FLOOR: not)."""
    summaries = [_summary(("n", [v, True], k)) for v, k in zip(values, verdicts)]
    assert fv.movement(B, summaries)["moves"] is moves


def test_consistent_b_is_where_every_named_statement_holds():
    """The report's b evidence: the b at which Task 2's settling and Task 3's peak both hold (1 and 3 of
    0 .. 10 here); none in common gives an empty set and says so."""
    bs = (0.0, 0.3, 1.0, 3.0, 10.0)
    settle = [
        _summary(("settling time (s)", v, k))
        for v, k in zip((None, None, 19, 6, 10), ["differs"] * 2 + ["matches"] * 3)
    ]
    peak = [
        _summary(("peak of x nearest second 5", v, k)) for v, k in zip((5, 5, 5, 5, 3.4), ["matches"] * 4 + ["differs"])
    ]
    parts = {2: fv.friction_part(2, bs, settle, 1.0, ""), 3: fv.friction_part(3, bs, peak, 1.0, "")}
    ev = fv.consistent_b(parts, {2: "settling time", 3: "peak of x"})
    assert ev["b_consistent"] == [1.0, 3.0] and ev["holds_for"] == "1 <= b <= 3", ev
    peak[3]["checks"][0]["verdict"] = peak[2]["checks"][0]["verdict"] = "differs"
    parts[3] = fv.friction_part(3, bs, peak, 1.0, "")
    ev = fv.consistent_b(parts, {2: "settling time", 3: "peak of x"})
    assert ev["b_consistent"] == [] and ev["text"].startswith("no b run"), ev


def test_task_verdict_differs_dominates_and_other_kinds_are_kept():
    """A task differs when one check differs, matches when all match, else carries its other kind."""
    assert task_verdict(["matches", "differs", "no claim in the report"]) == "differs"
    assert task_verdict(["matches", "matches"]) == "matches"
    assert task_verdict(["matches", "undetermined by the task"]) == "undetermined by the task"
    assert task_verdict(["no claim in the report"] * 2) == "no claim in the report"


# ---------------------------------------------------------------- the two new checks on constructed runs


def _free_fall(t, q_deg, pose=None, velocity=None, b=1.0):
    tr = SimpleNamespace(t=t, q=np.radians(q_deg), pose=pose, tcp_velocity=velocity)
    sc = SimpleNamespace(joint_damping=np.full(3, b), report={"stated": {"q_steady_deg": [-90, 0, 0]}})
    return SimpleNamespace(scenario=sc, trajectory=tr)


def test_task2_settling_is_the_time_the_swing_stays_within_the_band_and_must_come_after_second_5():
    """An angle decaying as 10 exp(-t/tau) deg enters the 1 deg band at tau ln 10 (to the sample); with
    tau = 4 s that is 9.21 s: after the report's second 5, so it matches; with tau = 1 s (2.3 s) it
    differs, the reason naming second 5; a swing of 5 deg that passes into the band only in the run's last
    0.4 s has not settled (SETTLED_HOLD_S) and differs. Fails if the band, the report's 5 s, the settle
    time or the hold are not the ones used."""
    t = np.arange(0, 30.0005, 0.001)
    for tau, ok in ((4.0, True), (1.0, False)):
        q = np.zeros((t.size, 3)) + [-90, 0, 0]
        q[:, 1] = 10 * np.exp(-t / tau)
        (c,) = fv.task_2_settling([_free_fall(t, q)], None)
        assert c.ours == pytest.approx(tau * np.log(10), abs=2e-3) and (c.verdict == "matches") is ok, c
        assert f"{c.ours:.3g} s" in c.reason and f"second {fv.REPORT_PEAK_S:g}" in c.reason
    q = np.zeros((t.size, 3)) + [-90, 0, 0]
    q[:, 0] += 5 * np.cos(t)
    (c,) = fv.task_2_settling([_free_fall(t, q, b=0.0)], None)
    assert c.ours is None and c.verdict == "differs" and "30 s" in c.reason and "b = 0" in c.reason, c


def test_task3_peak_is_the_maximum_of_x_nearest_second_5():
    """x = cos(2 pi (t - t0) / T) has maxima at t0 + k T: with T = 1.6 s, t0 = 0.2 s the nearest to 5 s is
    5.0 s (matches); with t0 = 0.8 s the nearest maximum is 4.0 or 5.6 s, 0.6 s away, beyond
    PEAK_TIME_TOL_S (differs); the minima are not peaks. Fails if minima count or the nearest is not taken."""
    t = np.arange(0, 20.0005, 0.001)
    q = np.zeros((t.size, 3))
    for t0, want, ok in ((0.2, 5.0, True), (0.8, 5.6, False)):
        x = np.cos(2 * np.pi * (t - t0) / 1.6)
        dx = -np.sin(2 * np.pi * (t - t0) / 1.6)
        pose = np.stack([x, 0 * x, 0 * x], axis=1)
        vel = np.stack([dx, 0 * x, 0 * x], axis=1)
        (c,) = fv.task_3_peak([_free_fall(t, q, pose, vel)], None)
        assert c.ours[0] == pytest.approx(want, abs=2e-3) and (c.verdict == "matches") is ok, c
        assert c.ours[2] == pytest.approx(1.6, abs=2e-3)
