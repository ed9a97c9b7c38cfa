"""The plant-friction sweep of `python -m sim report` (issue 12).

The report gives no joint friction; the headline runs use the robot file's link
damping (b = 1 N m s/rad, SPEC.md's choice). The sweep runs every task's scenarios
again with the plant's joint_damping replaced by b on every joint, b in SWEEP_B
(and, for the free fall, EXTRA_B), evaluates each task's own checks on those runs
(sim.verdicts: the same code as the headline verdicts), and keeps as "swept" every
task named by issue 12 (NAMED_TASKS) and every other whose verdict or a key number
moves with b (verdicts.friction.movement). A swept task's summary gets its friction
part (each check's number and verdict at each b, and where it holds) and a figure
overlaying the b values.

Which b a law sees: a law taking the friction b as an input (operational_space_control)
is given the plant's b at each b, as in the headline runs (the scenario's
controller.friction, when set, is kept). The runs at the headline b are the headline runs.
"""

from __future__ import annotations

import dataclasses
import time
from collections import defaultdict

import numpy as np

from . import analysis, verdicts
from .files import atomic_path
from .model import generated_model
from .native import SimulationError
from .plots import DPI, WIDTH, plt
from .run import Run, loop_of, simulate
from .scenario import Scenario, ScenarioError
from .verdicts import friction as fv
from .verdicts.runs import wrap_deg

SWEEP_B = (0.0, 0.1, 1.0)  # N m s/rad on every joint: issue 12's values
# Ours: the free fall runs in milliseconds; these bracket the b its report text is consistent with
# (Task 2: settled within the run; Task 3: still swinging at second 5).
EXTRA_B = {2: (0.3, 3.0, 10.0), 3: (0.3, 3.0, 10.0)}
NAMED_TASKS = (2, 9, 10, 16)  # issue 12 names these as friction-sensitive: always swept
# The report's statements about the free fall that bound its b: {task: fragment of the check's text}.
EVIDENCE_CLAIMS = {2: "settling time", 3: "peak of x nearest second"}


def b_values(task: int) -> tuple[float, ...]:
    return tuple(sorted(set(SWEEP_B) | set(EXTRA_B.get(task, ()))))


def with_friction(scenario: Scenario, b: float) -> Scenario:
    """The scenario with the plant's joint friction b on every joint (nothing else changed)."""
    return dataclasses.replace(scenario, joint_damping=np.full(scenario.dof, float(b)))


def uniform_b(scenario: Scenario) -> float | None:
    d = np.asarray(scenario.joint_damping, float)
    return float(d[0]) if np.all(d == d[0]) else None


def headline_b(runs: list[Run]) -> float | None:
    """The b all these runs share, or None when they differ or are not uniform."""
    bs = {uniform_b(r.scenario) for r in runs}
    return bs.pop() if len(bs) == 1 else None


@dataclasses.dataclass
class TaskSweep:
    task: int
    b_values: tuple[float, ...]
    summaries: list[dict | None]  # the task's summary (to_json) at each b; {"checks": [], "error": ...} on failure
    series: list[dict[str, dict]]  # at each b, per scenario of the task, what its figure shows (_series)
    movement: dict
    swept: bool
    why: str


def run_sweep(runs: list[Run], headline: dict[int, dict], log=print) -> dict[int, TaskSweep]:
    """Every task of `runs` at each of its b values; headline: the headline summaries by task."""
    by_task: dict[int, list[Run]] = defaultdict(list)
    for r in runs:
        if r.scenario.task is not None:
            by_task[r.scenario.task].append(r)
    per_b: dict[float, dict[int, tuple[dict | None, list[Run] | None]]] = defaultdict(dict)
    for b in sorted({b for t in by_task for b in b_values(t)}):
        t0 = time.perf_counter()
        tasks = [t for t in by_task if b in b_values(t)]
        # At a b every task runs at, all scenarios run (a task may compare with another's run: Tasks 6, 11).
        scope = [r for t in (by_task if b in SWEEP_B else tasks) for r in by_task[t]]
        at_b, failed, simulated = {}, {}, 0
        for r in scope:
            if uniform_b(r.scenario) == b:
                at_b[r.scenario.name] = r
                continue
            try:
                at_b[r.scenario.name] = simulate(with_friction(r.scenario, b))
                simulated += 1
            except (SimulationError, ScenarioError) as exc:  # refused or diverged at this b
                failed[r.scenario.name] = str(exc)
        ctx = verdicts.Context(at_b, generated_model)
        for t in tasks:
            names = [r.scenario.name for r in by_task[t]]
            if all(at_b.get(n) is by_task[t][i] for i, n in enumerate(names)):
                per_b[b][t] = (headline[t], _figure_series(t, by_task[t]))  # the headline runs themselves
                continue
            bad = [f"{n}: {failed[n]}" for n in names if n in failed]
            if bad:
                per_b[b][t] = ({"checks": [], "error": "; ".join(bad)}, {})
                continue
            task_runs = [at_b[n] for n in names]
            try:
                summary = verdicts.summarize(t, task_runs, ctx).to_json()
            except Exception as exc:  # a verdict that cannot be read at this b: say so, keep the report
                summary = {"checks": [], "error": f"{type(exc).__name__}: {exc}"}
            per_b[b][t] = (summary, _figure_series(t, task_runs))
        del at_b, ctx  # the runs at this b: only their summaries and figure series are kept
        log(
            f"friction b = {b:g} N m s/rad: {len(tasks)} tasks, {simulated} runs in {time.perf_counter() - t0:.2f} s"
            + (f"; failed: {', '.join(failed)}" if failed else "")
        )
    out = {}
    for t in sorted(by_task):
        bs = b_values(t)
        summaries = [per_b[b][t][0] for b in bs]
        m = fv.movement(bs, summaries)
        named = t in NAMED_TASKS
        why = ("named by issue 12; " if named else "") + fv.movement_text(m)
        out[t] = TaskSweep(t, bs, summaries, [per_b[b][t][1] for b in bs], m, named or m["moves"], why)
    return out


def headline_text(runs: list[Run]) -> dict:
    """Which b the headline runs use, and why (from the runs and their robot files)."""
    by_b = defaultdict(list)
    overrides = []
    for r in runs:
        by_b[uniform_b(r.scenario)].append(r.scenario.name)
        robot_b = np.array([float(link.damping) for link in r.scenario.robot.links])
        if not np.array_equal(robot_b, r.scenario.joint_damping):
            overrides.append(r.scenario.name)
    robots = sorted({r.scenario.robot_path.name for r in runs})
    b = headline_b(runs)
    if b is not None:
        text = f"b = {b:g} {fv.B_UNIT} on every joint, in every headline run"
    else:
        text = "b per run: " + "; ".join(f"{k} ({len(v)} runs)" for k, v in by_b.items())
    source = (
        f"the robot file's link damping ({', '.join(robots)}; SPEC.md's choice)"
        if not overrides
        else f"the robot file's link damping except in {', '.join(overrides)} (set in the scenario)"
    )
    with_b = sorted({r.gains.controller for r in runs if "b" in _law_inputs(r)})
    one = len(with_b) == 1
    laws = (
        f"of the laws run, {', '.join(with_b)} {'takes' if one else 'take'} the friction b as an input and "
        f"{'is' if one else 'are'} given the plant's b (in the sweep too); the other laws and the momentum "
        "observer do not model it"
        if with_b
        else "no law run and no observer models it"
    )
    return {"b": b, "text": f"{text}: {source}. The report gives no joint friction; {laws}"}


def _law_inputs(run: Run) -> tuple[str, ...]:
    """The inputs of the run's law, from its robot's controller table."""
    law = loop_of(run.scenario).api.controllers.get(run.gains.controller)
    return tuple(law.inputs) if law is not None else ()


def summary_part(sweeps: dict[int, TaskSweep], runs: list[Run]) -> dict:
    """The report-wide friction object of summary.json; sets each swept task's part (TaskSweep -> dict)."""
    parts = {}
    for t, s in sweeps.items():
        if s.swept:
            parts[t] = fv.friction_part(
                t, s.b_values, s.summaries, headline_b([r for r in runs if r.scenario.task == t]), s.why
            )
    evidence = fv.consistent_b(parts, EVIDENCE_CLAIMS)
    if evidence is not None:
        evidence["report_states"] = (
            "the report states no settling time for the free fall: it says the arm settles into q_steady "
            f"(3.1.1, Figure 3.1) and that, in the same run, the TCP reaches a peak at second {fv.REPORT_PEAK_S:g} "
            "(3.1.2, Figure 3.3), so it still swings then"
        )
        evidence["text"] = f"{evidence['report_states']}; {evidence['text']}"
    for t in EVIDENCE_CLAIMS:
        if t in parts and evidence is not None:
            parts[t]["evidence"] = evidence
    return {
        "headline": headline_text([r for r in runs if r.scenario.task is not None]),
        "b_values": list(SWEEP_B),
        "extra_b": {str(t): list(v) for t, v in EXTRA_B.items()},
        "rule": (
            f"each task's checks are evaluated at every b of its list; a task is swept (friction table and "
            f"figure) when issue 12 names it ({', '.join(map(str, NAMED_TASKS))}) or when at least one "
            f"check's verdict changes with b or a number of its 'ours' moves by more than "
            f"{fv.KEY_NUMBER_MOVE:.0%} of its size (numbers below {fv.ROUNDING_FLOOR:g} are rounding level)"
        ),
        "swept_tasks": sorted(parts),
        "not_swept": [{"task": t, "why": s.why} for t, s in sweeps.items() if not s.swept],
        "verdict_kinds": fv.FRICTION_KINDS,
        "evidence": evidence,
        "tasks": parts,
    }


# ---------------------------------------------------------------- figures


def _series(task: int, run: Run) -> dict:
    """The quantity a task's friction figure shows for one run, on the run's output rows."""
    sc, g = run.scenario, run.gains
    tr = run.trajectory.every(sc.output_every)
    model = generated_model(sc.robot, sc.generated)
    if task == 2:
        dev = np.abs(wrap_deg(np.degrees(tr.q) - np.asarray(sc.report["stated"]["q_steady_deg"], float))).max(axis=1)
        band = fv.SETTLE_BAND_DEG
        return {
            "t": tr.t,
            "y": [dev],
            "ylabel": "max |q - q_steady| (deg)",
            "log": True,
            "hline": band,
            "ymin": band / 1e3,
        }
    if task == 3:
        peaks = fv.x_maxima(run)
        marks = []
        if peaks.size:
            t_p = float(peaks[np.argmin(np.abs(peaks - fv.REPORT_PEAK_S))])
            marks = [(t_p, float(run.trajectory.pose[np.searchsorted(run.trajectory.t, t_p), 0]))]
        return {
            "t": tr.t,
            "y": [tr.pose[:, 0]],
            "ylabel": "TCP x (m)",
            "note": f"o: the maximum of x nearest second {fv.REPORT_PEAK_S:g}",
            "vline": fv.REPORT_PEAK_S,
            "xmax": PEAK_WINDOW * fv.REPORT_PEAK_S,
            "marks": marks,
        }
    if task == 8:
        det = np.linalg.det(np.asarray(model.jacobian(tr.q)))
        return {"t": tr.t, "y": [det], "ylabel": "det J"}
    if task == 16:
        speed = analysis.self_motion_speed(tr, model)
        return {
            "t": tr.t,
            "y": [speed],
            "ylabel": "|dq| in ker J (rad/s)",
            "log": True,
            "hline": verdicts.SELF_MOTION_SPEED,
        }
    if task == 17:
        exact = "exact_measure" in sc.name
        m = tr.manipulability if exact else tr.manipulability_report
        return {"t": tr.t, "y": [m], "ylabel": "m exact" if exact else "m_kin", "log": True, "hline": g.m_threshold}
    if sc.observer_gain is not None:
        return {"t": tr.t, "y": [np.linalg.norm(tr.tau_hat, axis=1)], "ylabel": "|tau_hat| (N m)", "log": task == 10}
    if g.x_d is not None:
        start = tr.pose[0, :2] - g.x_d
        along = (tr.pose[:, :2] - g.x_d) @ (start / np.linalg.norm(start))
        return {"t": tr.t, "y": [along], "ylabel": "TCP - x_d along the start (m)", "hline": 0.0}
    if g.q_d is not None:
        step = sc.q0 - g.q_d
        cols = [(tr.q[:, i] - g.q_d[i]) / step[i] for i in range(tr.dof) if abs(step[i]) > 1e-9]
        return {"t": tr.t, "y": cols, "ylabel": "(q - q_d) / (q0 - q_d)", "hline": 0.0}
    return {"t": tr.t, "y": [np.degrees(tr.q[:, i]) for i in range(tr.dof)], "ylabel": "q (deg)"}


def _figure_series(task: int, runs: list[Run]) -> dict[str, dict]:
    return {r.scenario.name: _series(task, r) for r in runs}


def figure_data(sweep: TaskSweep) -> dict:
    """Per scenario of the task, the series at each b (drawn in the figure pool)."""
    panels: dict[str, list] = {}
    for b, series in zip(sweep.b_values, sweep.series):
        for name, s in series.items():
            panels.setdefault(name, []).append((b, s))
    return {"task": sweep.task, "panels": panels}


LINESTYLES = ("-", "--", ":", "-.")
PEAK_WINDOW = 3  # Task 3's panel shows the first this many times the report's peak time
LOG_DECADES = 1e-7  # a log panel shows values down to this fraction of its largest


def save_friction_figure(data: dict, path) -> None:
    """One panel per scenario of the task, one colour per plant friction b (line style per joint where several)."""
    panels = data["panels"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(WIDTH, 2.1 * len(panels) + 0.7), squeeze=False)
    try:
        colours = {}
        for ax, (name, series) in zip(axes[:, 0], panels.items()):
            for b, s in series:
                colour = colours.setdefault(b, f"C{len(colours)}")
                for j, y in enumerate(s["y"]):
                    y = np.maximum(np.abs(y), 1e-12) if s.get("log") else y
                    label = f"b = {b:g}" + (f", joint {j + 1}" if len(s["y"]) > 1 else "")
                    ax.plot(s["t"], y, color=colour, ls=LINESTYLES[j % len(LINESTYLES)], lw=1.0, label=label)
                for mark in s.get("marks", ()):
                    ax.plot(*mark, "o", color=colour, ms=5)
            s = series[0][1]
            if s.get("log"):
                ax.set_yscale("log")
            if s.get("ymin") is not None:
                ax.set_ylim(bottom=s["ymin"])
            elif s.get("log"):  # seven decades below the largest value: a zero at t = 0 would stretch the axis
                top = max(float(np.max(np.abs(y))) for _, x in series for y in x["y"])
                ax.set_ylim(bottom=top * LOG_DECADES)
            if s.get("hline") is not None and (s["hline"] > 0 or not s.get("log")):
                ax.axhline(s["hline"], color="k", ls="--", lw=0.7)
            if s.get("vline") is not None:
                ax.axvline(s["vline"], color="k", ls=":", lw=0.9)
            ax.set_ylabel(s["ylabel"], fontsize=8)
            if s.get("note"):
                ax.text(0.01, 0.03, s["note"], transform=ax.transAxes, fontsize=7)
            ax.set_title(name, fontsize=8)
            ax.grid(True, lw=0.3)
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
            ax.set_xlim(s["t"][0], min(s["t"][-1], s.get("xmax", np.inf)))
        axes[-1, 0].set_xlabel("t (s)")
        fig.suptitle(f"Task {data['task']} at each plant friction b ({fv.B_UNIT})", fontsize=10)
        h = fig.get_figheight()
        fig.subplots_adjust(left=0.11, right=0.83, top=1 - 0.65 / h, bottom=0.45 / h, hspace=0.5)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI, format="png")
    finally:
        plt.close(fig)


def figure_name(task: int) -> str:
    return f"task{task:02d}_friction.png"
