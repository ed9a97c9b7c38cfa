"""The report's plant-friction sweep (issue 12), end to end: a small report (Tasks 2, 3 and 10)
writes the friction parts; their numbers are those of runs made here through sim.run with the
plant's joint_damping replaced, computed with plain numpy; the page shows each swept task's
friction section and figure and states the headline b."""

from __future__ import annotations

import dataclasses
import html
import json

import numpy as np
import pytest
from sim_helpers import SCENARIOS

from sim import friction
from sim.report import make_report
from sim.run import simulate
from sim.scenario import load_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NAMES = ("task02_free_fall", "task03_tcp_pose_velocity", "task10_observer_no_wall", "task10_observer_wall")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("friction") / "report"
    scenarios = [load_scenario(SCENARIOS / f"{n}.yaml") for n in NAMES]
    summary = make_report(out, scenarios, log=lambda _: None, workers=1)
    return out, summary, {s.name: s for s in scenarios}


def _task(summary, task):
    return next(t for t in summary["tasks"] if t["task"] == task)


def _claim(part, fragment):
    found = [c for c in part["claims"] if fragment in c["what"]]
    assert len(found) == 1, [c["what"] for c in part["claims"]]
    return found[0]


def _at(part, b):
    return part["b_values"].index(b)


def test_task10_observer_ratio_at_b_0_1_is_that_of_runs_made_with_that_friction(report):
    """The friction table's "peak |tau_hat| without / with wall" at b = 0.1 equals the ratio of the
    largest |tau_hat| entries of the two Task 10 scenarios re-run here with joint_damping = 0.1 (numpy on
    the trajectories); differs when the sweep does not replace the plant's friction (it then shows the
    headline's 0.16) or reads another run."""
    _, summary, sc = report
    part = _task(summary, 10)["friction"]
    b = 0.1
    runs = {n: simulate(dataclasses.replace(sc[n], joint_damping=np.full(3, b))) for n in NAMES[2:]}
    ratio = (
        np.abs(runs["task10_observer_no_wall"].trajectory.tau_hat).max()
        / np.abs(runs["task10_observer_wall"].trajectory.tau_hat).max()
    )
    got = _claim(part, "without wall / with wall")["ours"][_at(part, b)]
    assert got == pytest.approx(ratio, rel=1e-5), (got, ratio)
    headline = _claim(part, "without wall / with wall")["ours"][_at(part, 1.0)]
    assert abs(headline - ratio) > 0.1 * headline, "b = 0.1 should move the ratio well away from b = 1's"


def test_task2_settling_time_at_b_3_is_that_of_a_run_with_that_friction(report):
    """Task 2's settling time (every joint within 1 deg of q_steady from then on) at b = 3 equals the
    first time after the last sample more than 1 deg away, in the free fall re-run here with
    joint_damping = 3; at b = 0 the swing never settles within the run (null)."""
    _, summary, sc = report
    part = _task(summary, 2)["friction"]
    tr = simulate(dataclasses.replace(sc["task02_free_fall"], joint_damping=np.full(3, 3.0))).trajectory
    want = np.array(sc["task02_free_fall"].report["stated"]["q_steady_deg"], float)
    dev = np.abs((np.degrees(tr.q) - want + 180.0) % 360.0 - 180.0).max(axis=1)
    last_out = np.nonzero(dev > 1.0)[0][-1]
    settled = _claim(part, "settling time")
    assert settled["ours"][_at(part, 3.0)] == pytest.approx(tr.t[last_out + 1], abs=1e-9)
    assert settled["ours"][_at(part, 0.0)] is None and settled["verdicts"][_at(part, 0.0)] == "differs"


def test_the_headline_b_column_is_the_headline_check(report):
    """At the headline b (1 N m s/rad, the robot file's) each friction row holds the headline check's own
    number and verdict, in the headline's order: fails when a row's columns are not in the order of
    b_values, or the headline b is not the runs' b."""
    _, summary, _ = report
    for task in summary["tasks"]:
        part = task["friction"]
        i = _at(part, part["headline_b"])
        assert [c["ours"][i] for c in part["claims"]] == [c["ours"] for c in task["checks"]]
        assert [c["verdicts"][i] for c in part["claims"]] == [c["verdict"] for c in task["checks"]]


def test_task3_peak_at_second_5_is_a_check_with_its_time_at_each_b(report):
    """Task 3 carries the report's "peak (e.g., at second 5)" as a check: the time of the maximum of x
    nearest 5 s, which is a maximum of x in the run (dx changes sign from + to - there), at each b."""
    _, summary, sc = report
    task = _task(summary, 3)
    peak = next(c for c in task["checks"] if "peak of x" in c["what"])
    t_p = peak["ours"][0]
    assert peak["verdict"] == "matches" and abs(t_p - 5.0) <= 0.5, peak
    tr = simulate(sc["task03_tcp_pose_velocity"]).trajectory
    k = int(np.searchsorted(tr.t, t_p))
    window = tr.pose[k - 50 : k + 51, 0]
    assert window.argmax() == 50, "the check's time is not the maximum of x"
    row = _claim(task["friction"], "peak of x")
    assert all(v is not None for v in row["ours"]) and len(row["ours"]) == len(friction.b_values(3))


def test_summary_states_the_headline_b_and_the_report_evidence(report):
    """summary.json says which b the headline runs use and why (the robot file's damping, the report gives
    none) and what the report's free fall says about b; on disk as returned."""
    out, summary, _ = report
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    fr = on_disk["friction"]
    assert fr["headline"]["b"] == 1.0 and "robot file" in fr["headline"]["text"]
    assert "report gives no joint friction" in fr["headline"]["text"]
    assert fr["swept_tasks"] == [2, 3, 10], fr["swept_tasks"]
    ev = fr["evidence"]
    settle = _claim(on_disk["tasks"][0]["friction"], "settling time")
    peak = _claim(on_disk["tasks"][1]["friction"], "peak of x")
    both = [
        b
        for b, s, p in zip(on_disk["tasks"][0]["friction"]["b_values"], settle["verdicts"], peak["verdicts"])
        if s == p == "matches"
    ]
    assert ev["b_consistent"] == both and both, ev
    assert on_disk == json.loads(json.dumps(summary))


def test_page_shows_the_friction_section_of_each_swept_task(report):
    """index.html states the headline b, and for every swept task has its friction section (a column
    per b run, each claim's friction verdict) and its figure, written as a PNG."""
    out, summary, _ = report
    page = html.unescape((out / "index.html").read_text(encoding="utf-8"))
    assert summary["friction"]["headline"]["text"] in page
    for t in summary["friction"]["swept_tasks"]:
        part = _task(summary, t)["friction"]
        start = page.index(f"id='friction{t}'")
        section = page[start : page.index("</div>", start)]
        for b in part["b_values"]:
            assert f"<th>b = {b:g}</th>" in section, (t, b)
        for c in part["claims"]:
            assert c["what"] in section and c["friction_verdict"] in section, (t, c["what"])
        assert f"src='{part['figure']}'" in section
        assert (out / part["figure"]).read_bytes()[:8] == PNG_MAGIC
