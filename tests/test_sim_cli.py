"""Command line and outputs: `python -m sim run` and `python -m sim report`."""

from __future__ import annotations

import html
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from sim_helpers import ROOT, SCENARIOS, run, scenario_data

from sim.report import make_report
from sim.scenario import load_scenario
from sim.trajectory import read_csv

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "task10"
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "run", str(SCENARIOS / "task10_observer_wall.yaml"), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_run_writes_trajectory_csv_with_t_q_dq_first_and_the_figure(cli_run):
    out, _ = cli_run
    cols = read_csv(out / "trajectory.csv")
    header = list(cols)
    assert header[:7] == ["t", "q1", "q2", "q3", "dq1", "dq2", "dq3"], header[:7]
    for name in ("tau1", "x", "y", "phi", "dx", "dy", "tau_hat1", "tau_ext1", "penetration", "manipulability"):
        assert name in header, f"column {name} missing from {header}"
    assert (out / "figure.png").read_bytes()[:8] == PNG_MAGIC, "figure.png is not a PNG"


def test_csv_rows_are_the_simulated_states_every_output_step(cli_run):
    out, _ = cli_run
    cols = read_csv(out / "trajectory.csv")
    r = run("task10_observer_wall")
    kept = r.trajectory.every(r.scenario.output_every)
    assert cols["t"].size == 1001 and np.allclose(cols["t"], kept.t, atol=1e-12), cols["t"][:3]
    for i in range(3):
        assert np.allclose(cols[f"q{i + 1}"], kept.q[:, i], rtol=1e-9, atol=1e-12), f"q{i + 1} differs"
        assert np.allclose(cols[f"tau_hat{i + 1}"], kept.tau_hat[:, i], rtol=1e-9, atol=1e-9), f"tau_hat{i + 1}"
    assert np.allclose(cols["x"], kept.pose[:, 0], rtol=1e-9, atol=1e-12)


def test_run_prints_one_summary_line(cli_run):
    _, proc = cli_run
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("task10_observer_wall: 10000 steps in"), proc.stdout


def _run_cli(tmp_path, data):
    bad = tmp_path / "diverges.yaml"
    data["robot"] = str(ROOT / "robots" / "planar3.yaml")
    bad.write_text(yaml.safe_dump(data), encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "run", str(bad), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 2, proc.returncode
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not out.exists(), "output written for a failed run"
    return bad, proc.stderr.strip()


def test_a_run_beyond_the_sampled_damping_limit_is_refused_before_it_starts(tmp_path):
    """Task 5's K_d = 180 at dt = 1 ms breaks dt lambda(M^-1 K_d) < 2: one line naming K_d, nothing run."""
    bad, err = _run_cli(tmp_path, scenario_data("task05_pd_overdamped") | {"dt": 0.001})
    assert err.startswith(f"error: {bad}: controller.K_d: breaks the sampled damping limit"), err


def test_a_diverging_run_names_the_gain_that_broke_it_in_one_line(tmp_path):
    """A stiff joint spring (K_p = 1e6, dt omega ~ 9) passes the damping pre-check and diverges in
    the loop: one line naming K_p and the quantity that diverged, nothing written."""
    data = {
        "duration": 2,
        "dt": 0.001,
        "q0_deg": [0, 0, 0],
        "controller": {"type": "joint_pd", "q_d_deg": [90, 0, 0], "K_p": 1e6, "K_d": 1},
    }
    bad, err = _run_cli(tmp_path, data)
    assert err.startswith(f"error: {bad}: controller.K_p: the state became non-finite"), err
    assert "diverged first" in err and "held spring" in err, err


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    names = ["task04_gravity_compensation", "task10_observer_wall", "task10_observer_no_wall"]
    lines: list[str] = []
    summary = make_report(out, [load_scenario(SCENARIOS / f"{n}.yaml") for n in names], log=lines.append, workers=1)
    return out, summary, lines


def test_report_writes_summary_with_ours_the_reports_value_and_a_verdict(small_report):
    out, summary, _ = small_report
    on_disk = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert [t["task"] for t in on_disk["tasks"]] == [4, 10], on_disk["tasks"]
    for task in on_disk["tasks"]:
        assert task["verdict"] in ("matches", "differs") and task["checks"], task
        for check in task["checks"]:
            assert {"what", "ours", "report", "verdict", "reason"} <= set(check), check
            if check["verdict"] == "differs":
                assert check["reason"], f"a 'differs' without a reason: {check}"
    t10 = next(t for t in on_disk["tasks"] if t["task"] == 10)
    contact = next(c for c in t10["checks"] if c["what"] == "contact time (s)")
    assert contact["report"] == 2.47047 and isinstance(contact["ours"], float), contact


def test_report_page_shows_each_runs_figure_beside_the_reports_claim(small_report):
    out, _, _ = small_report
    page = (out / "index.html").read_text(encoding="utf-8")
    for name in ("task04_gravity_compensation", "task10_observer_wall", "task10_observer_no_wall"):
        assert f"src='{name}/figure.png'" in page, f"{name} figure not on the page"
        assert (out / name / "figure.png").read_bytes()[:8] == PNG_MAGIC
        assert (out / name / "trajectory.csv").exists()
    claim = load_scenario(SCENARIOS / "task10_observer_wall.yaml").report["claim"]
    assert claim[:60] in html.unescape(page), "the report's claim is not on the page"


def test_report_page_shows_markup_in_the_data_as_text(small_report):
    """A claim, a check and a scenario name holding markup and quotes appear as text: the page has no tag
    or attribute from the data; fails when the page's template stops escaping (autoescape off)."""
    from sim.report import render_html

    _, summary, _ = small_report
    hostile = "<script>alert('x')</script> \"q\" & <blink>"
    summary = json.loads(json.dumps(summary))
    task = summary["tasks"][0]
    task["checks"][0]["what"] = task["runs"][0]["claim"] = hostile
    task["runs"][0]["scenario"] = "a' onerror='x"
    page = render_html(summary)
    assert "<script>" not in page and "<blink>" not in page and "onerror='x" not in page
    assert page.count(hostile) == 0 and html.unescape(page).count(hostile) == 2


def test_report_prints_progress_per_task(small_report):
    _, _, lines = small_report
    progress = [line for line in lines if line.startswith("[")]
    assert len(progress) == 3 and "task10_observer_wall" in progress[1], progress
    assert any(line.startswith("task 10: ") for line in lines), lines


def test_a_failing_report_leaves_the_previous_report_untouched(small_report, monkeypatch):
    """A run that fails while writing (its runs' CSVs and figures already staged, the page failing) leaves
    every file of the previous report (bytes and mtime) and no stage folder; fails if the folder is
    replaced, or files are moved in before the whole report is written."""
    import sim.report

    out, _, _ = small_report

    def files():
        return {
            str(p.relative_to(out)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(out.rglob("*"))
            if p.is_file()
        }

    before = files()

    def broken_page(summary):
        raise RuntimeError("the page failed after the runs' files were written")

    monkeypatch.setattr(sim.report, "render_html", broken_page)
    with pytest.raises(RuntimeError, match="page failed"):
        make_report(out, [load_scenario(SCENARIOS / "task04_gravity_compensation.yaml")], log=lambda _: None, workers=1)
    assert files() == before, "the previous report changed"
    leftovers = [p.name for p in (out / ".armgen").iterdir() if p.name.startswith("stage-")]
    assert not leftovers, f"staging directories left behind: {leftovers}"


def test_task16_report_compares_the_tcp_gap_of_both_laws_in_one_figure(tmp_path):
    """The Task 16 section carries a figure of the TCP distance between the runs with
    and without nullspace damping, one curve per law (report's, static, operational space)."""
    names = sorted(p.stem for p in SCENARIOS.glob("task16_*.yaml"))
    assert len(names) == 8, names  # 5 of the Cartesian reading and the operational-space law, 3 of the joint reading
    out = tmp_path / "report"
    summary = make_report(out, [load_scenario(SCENARIOS / f"{n}.yaml") for n in names], log=lambda _: None, workers=1)
    t16 = next(t for t in summary["tasks"] if t["task"] == 16)
    assert t16.get("figures") == ["task16_tcp_gap.png"], t16.get("figures")
    assert (out / "task16_tcp_gap.png").read_bytes()[:8] == PNG_MAGIC
    assert "src='task16_tcp_gap.png'" in (out / "index.html").read_text(encoding="utf-8")
