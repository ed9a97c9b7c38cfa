"""`python -m sim report`: run every scenario, write figures, CSVs, summary.json, index.html.

All scenarios and the output folder are checked before anything runs; every
file is written in one transaction (armgen/output.py) that replaces or removes
only the files of the previous report's manifest, so a failure leaves the
previous report untouched and nothing else in the folder is ever touched.
"""
from __future__ import annotations

import html
import json
import multiprocessing
import time
from collections import defaultdict
from pathlib import Path

from armgen.output import OutputFolder

from . import verdicts
from .model import generated_model
from .plots import save_figure, save_tcp_gap_figure
from .run import Run, simulate
from .scenario import Scenario, load_scenario
from .trajectory import write_csv

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
FIGURE_WORKERS = 2          # the machine has 2 cores; figures dominate the report's wall time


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
    return {"tasks": tasks,
            "matches": sum(t["verdict"] == "matches" for t in tasks),
            "differs": sum(t["verdict"] == "differs" for t in tasks)}


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) + "}"
    return str(v)


def render_html(summary: dict) -> str:
    e = html.escape
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>Simulation vs report</title><style>",
             "body{font-family:sans-serif;max-width:1300px;margin:auto;padding:1em}"
             ".run{display:flex;gap:1.5em;align-items:flex-start;border-top:1px solid #ccc;padding:1em 0}"
             ".run img{width:640px;flex:none}.side{flex:1}"
             "blockquote{background:#f5f5f0;margin:0;padding:.5em 1em;border-left:4px solid #bba}"
             "table{border-collapse:collapse;font-size:90%;margin:.5em 0}td,th{border:1px solid #ccc;padding:3px 6px;"
             "vertical-align:top}.matches{color:#070}.differs{color:#a40}</style></head><body>",
             "<h1>The report's tasks on the generated code</h1>",
             f"<p>{summary['matches']} tasks match the report, {summary['differs']} differ (reasons given). "
             "Each figure is our run; the report's claim for it is beside it.</p>"]
    for task in summary["tasks"]:
        v = task["verdict"]
        parts.append(f"<h2 id='task{task['task']}'>Task {task['task']}: <span class='{v}'>{v}</span></h2>")
        parts.append("<table><tr><th>check</th><th>ours</th><th>report</th><th>verdict</th><th>reason</th></tr>")
        for c in task["checks"]:
            parts.append(f"<tr><td>{e(c['what'])}</td><td>{e(_fmt(c['ours']))}</td><td>{e(_fmt(c['report']))}</td>"
                         f"<td class='{c['verdict']}'>{c['verdict']}</td><td>{e(c['reason'])}</td></tr>")
        parts.append("</table>")
        for name in task.get("figures", []):
            parts.append(f"<p><img src='{e(name)}' alt='{e(name)}'></p>")
        for run in task["runs"]:
            parts.append(f"<div class='run'><img src='{e(run['scenario'])}/figure.png' alt='{e(run['scenario'])}'>"
                         f"<div class='side'><h3>{e(run['title'] or run['scenario'])}</h3>"
                         f"<p><b>Report (Figure {e(str(run['report_figure']))}):</b></p>"
                         f"<blockquote>{e(run['claim'] or '')}</blockquote>"
                         f"<p><b>Stated:</b> {e(_fmt(run['stated']))}</p>"
                         f"<p>Scenario <code>{e(run['scenario'])}.yaml</code>, {run['steps']} steps of "
                         f"{run['dt']:g} s in {run['loop_seconds']:.3g} s (C loop); "
                         f"<a href='{e(run['scenario'])}/trajectory.csv'>trajectory.csv</a></p></div></div>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def make_report(out, scenarios: list[Scenario] | None = None, log=print, workers: int = FIGURE_WORKERS,
                force: bool = False) -> dict:
    """Simulate the scenarios and write the report into ``out`` (a path, opened and checked before the
    first run, or an armgen.output.OutputFolder)."""
    t_start = time.perf_counter()
    scenarios = discover() if scenarios is None else scenarios
    folder = out if isinstance(out, OutputFolder) else \
        OutputFolder(out, "sim-report", tool="python -m sim report", force=force)
    runs = []
    for i, sc in enumerate(scenarios, 1):
        r = simulate(sc)
        runs.append(r)
        log(f"[{i:2d}/{len(scenarios)}] task {sc.task or '-':>2} {sc.name:<45s} {sc.n_steps:7d} steps "
            f"{r.wall_seconds * 1e3:7.1f} ms")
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
