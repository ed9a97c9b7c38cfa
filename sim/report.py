"""`python -m sim report`: run every scenario, write figures, CSVs, summary.json, index.html.

All scenarios and the output folder are checked before anything runs; every
file is written in one transaction (armgen/output.py) that replaces or removes
only the files of the previous report's manifest, so a failure leaves the
previous report untouched and nothing else in the folder is ever touched.
"""

from __future__ import annotations

import json
import multiprocessing
import time
from collections import defaultdict
from pathlib import Path

from armgen.output import OutputFolder
from armgen.paths import resource
from armgen.templates import render

from . import verdicts
from .model import generated_model
from .plots import save_figure, save_tcp_gap_figure
from .run import Run, simulate
from .scenario import Scenario, load_scenario
from .trajectory import write_csv

SCENARIO_DIR = resource("sim/scenarios")  # the repository's, or the installed copy (armgen/paths.py)
FIGURE_WORKERS = 2  # the machine has 2 cores; figures dominate the report's wall time


def discover(directory: Path = SCENARIO_DIR) -> list[Scenario]:
    """Every scenario file, validated (raises ScenarioError on the first bad one)."""
    return [load_scenario(p) for p in sorted(Path(directory).glob("*.yaml"))]


def _write_run(job) -> str:
    scenario, gains, trajectory, folder = job
    folder.mkdir(parents=True, exist_ok=True)
    write_csv(trajectory, folder / "trajectory.csv")
    save_figure(scenario, gains, trajectory, folder / "figure.png")
    return scenario.name


def write_run_outputs(runs: list[Run], out: Path, workers: int = FIGURE_WORKERS) -> None:
    jobs = [(r.scenario, r.gains, r.trajectory.every(r.scenario.output_every), out / r.scenario.name) for r in runs]
    if workers > 1 and len(jobs) > 1:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            for _ in pool.imap_unordered(_write_run, jobs):
                pass
    else:
        for job in jobs:
            _write_run(job)


def write_task_figures(runs: list[Run], out: Path) -> dict[int, list[str]]:
    """Figures that compare the runs of one task; {task: [file names in out]}."""
    figures: dict[int, list[str]] = {}
    gaps = verdicts.task16_tcp_gaps(runs)
    if gaps:
        save_tcp_gap_figure(gaps, out / "task16_tcp_gap.png", verdicts.TASK16_TCP_BOUND)
        figures[16] = ["task16_tcp_gap.png"]
    return figures


def build_summary(runs: list[Run]) -> dict:
    by_task: dict[int, list[Run]] = defaultdict(list)
    for r in runs:
        if r.scenario.task is not None:
            by_task[r.scenario.task].append(r)
    ctx = verdicts.Context({r.scenario.name: r for r in runs}, generated_model)
    tasks = [verdicts.summarize(task, by_task[task], ctx).to_json() for task in sorted(by_task)]
    return {
        "tasks": tasks,
        "matches": sum(t["verdict"] == "matches" for t in tasks),
        "differs": sum(t["verdict"] == "differs" for t in tasks),
    }


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) + "}"
    return str(v)


def render_html(summary: dict) -> str:
    """index.html from templates/sim/index.html.j2 (every value escaped)."""
    return render("sim/index.html.j2", autoescape=True, summary=summary, fmt=_fmt)


def make_report(
    out, scenarios: list[Scenario] | None = None, log=print, workers: int = FIGURE_WORKERS, force: bool = False
) -> dict:
    """Simulate the scenarios and write the report into ``out`` (a path, opened and checked before the
    first run, or an armgen.output.OutputFolder)."""
    t_start = time.perf_counter()
    scenarios = discover() if scenarios is None else scenarios
    folder = (
        out
        if isinstance(out, OutputFolder)
        else OutputFolder(out, "sim-report", tool="python -m sim report", force=force)
    )
    runs = []
    for i, sc in enumerate(scenarios, 1):
        r = simulate(sc)
        runs.append(r)
        log(
            f"[{i:2d}/{len(scenarios)}] task {sc.task or '-':>2} {sc.name:<45s} {sc.n_steps:7d} steps "
            f"{r.wall_seconds * 1e3:7.1f} ms"
        )
    t_sim = time.perf_counter()
    summary = build_summary(runs)
    with folder.transaction() as tx:
        write_run_outputs(runs, tx.root, workers)
        task_figures = write_task_figures(runs, tx.root)
        for task in summary["tasks"]:
            if task["task"] in task_figures:
                task["figures"] = task_figures[task["task"]]
        t_out = time.perf_counter()
        summary["timing_s"] = {"simulate": round(t_sim - t_start, 3), "outputs": round(t_out - t_sim, 3)}
        tx.write_text("summary.json", json.dumps(summary, indent=1) + "\n")
        tx.write_text("index.html", render_html(summary))
    for task in summary["tasks"]:
        why = f" ({task['reason']})" if task["verdict"] != "matches" else ""
        log(f"task {task['task']:>2}: {task['verdict']}{why}")
    log(f"report: {Path(folder.given) / 'index.html'} ({time.perf_counter() - t_start:.1f} s)")
    return summary
