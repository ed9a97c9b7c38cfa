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

from . import friction, verdicts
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


def _do(job):
    fn, args = job
    return fn(*args)


def write_run_outputs(runs: list[Run], out: Path, workers: int = FIGURE_WORKERS, extra_jobs=()) -> None:
    """Each run's CSV and figure, and extra_jobs ((function, args) pairs: the friction figures), in one pool."""
    jobs = [
        (_write_run, ((r.scenario, r.gains, r.trajectory.every(r.scenario.output_every), out / r.scenario.name),))
        for r in runs
    ] + list(extra_jobs)
    if workers > 1 and len(jobs) > 1:
        with multiprocessing.get_context("fork").Pool(workers) as pool:
            for _ in pool.imap_unordered(_do, jobs):
                pass
    else:
        for job in jobs:
            _do(job)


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
    kinds: dict[str, int] = {}
    for t in tasks:
        kinds[t["verdict"]] = kinds.get(t["verdict"], 0) + 1
    return {
        "tasks": tasks,
        "matches": kinds.get("matches", 0),
        "differs": kinds.get("differs", 0),
        "verdict_counts": kinds,
        "verdict_kinds": dict(getattr(verdicts.check, "VERDICT_KINDS", {})),
        "task_verdict": verdicts.summary.TASK_VERDICT_RULE,
    }


def add_friction(summary: dict, runs: list[Run], log=print) -> dict[int, friction.TaskSweep]:
    """Run the friction sweep (sim/friction.py) and attach its parts: summary["friction"] and, per swept
    task, task["friction"] (with the name of its figure). Returns the sweeps (their runs draw the figures)."""
    headline = {t["task"]: t for t in summary["tasks"]}
    sweeps = friction.run_sweep(runs, headline, log)
    part = friction.summary_part(sweeps, runs)
    for t, p in part.pop("tasks").items():
        p["figure"] = friction.figure_name(t)
        headline[t]["friction"] = p
    summary["friction"] = part
    return {t: s for t, s in sweeps.items() if s.swept}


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
    out,
    scenarios: list[Scenario] | None = None,
    log=print,
    workers: int = FIGURE_WORKERS,
    force: bool = False,
    sweep_friction: bool = True,
) -> dict:
    """Simulate the scenarios and write the report into ``out`` (a path, opened and checked before the
    first run, or an armgen.output.OutputFolder); with sweep_friction, also the plant-friction sweep
    of the scenarios' tasks (sim/friction.py)."""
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
    t_verdicts = time.perf_counter()
    swept = add_friction(summary, runs, log) if sweep_friction else {}
    t_sweep = time.perf_counter()
    with folder.transaction() as tx:
        figure_jobs = [
            (friction.save_friction_figure, (friction.figure_data(s), tx.root / friction.figure_name(t)))
            for t, s in swept.items()
        ]
        write_run_outputs(runs, tx.root, workers, figure_jobs)
        task_figures = write_task_figures(runs, tx.root)
        for task in summary["tasks"]:
            if task["task"] in task_figures:
                task["figures"] = task_figures[task["task"]]
        t_out = time.perf_counter()
        summary["timing_s"] = {
            "simulate": round(t_sim - t_start, 3),
            "verdicts": round(t_verdicts - t_sim, 3),
            "friction_sweep": round(t_sweep - t_verdicts, 3),
            "outputs": round(t_out - t_sweep, 3),
        }
        tx.write_text("summary.json", json.dumps(summary, indent=1) + "\n")
        tx.write_text("index.html", render_html(summary))
    for task in summary["tasks"]:
        why = f" ({task['reason']})" if task["verdict"] != "matches" else ""
        log(f"task {task['task']:>2}: {task['verdict']}{why}")
    log(f"report: {Path(folder.given) / 'index.html'} ({time.perf_counter() - t_start:.1f} s)")
    return summary
