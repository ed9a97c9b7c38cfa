"""A task's summary: its runs' descriptions and its checks, from the task's
verdict function (one per report task, in the family modules)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from ..run import Run
from . import cartesian, free_motion, joint, nullspace, observer, singularity
from .check import Check, plain

TASKS = {
    2: free_motion.task_2,
    3: free_motion.task_3,
    4: joint.task_4,
    5: joint.task_5,
    6: joint.task_6,
    7: joint.task_7,
    8: cartesian.task_8,
    9: cartesian.task_9,
    10: observer.task_10,
    11: observer.task_11,
    12: observer.task_12,
    16: nullspace.task_16,
    17: singularity.task_17,
}


@dataclass
class TaskSummary:
    task: int
    runs: list[dict] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        return "matches" if all(c.verdict == "matches" for c in self.checks) else "differs"

    def to_json(self) -> dict:
        return {
            "task": self.task,
            "verdict": self.verdict,
            "reason": "; ".join(c.reason for c in self.checks if c.verdict != "matches"),
            "checks": [asdict(c) for c in self.checks],
            "runs": self.runs,
        }


class Context:
    """What a task's verdict may look at beyond its own runs."""

    def __init__(self, runs: dict[str, Run], model_for):
        self.runs = runs
        self._model_for = model_for

    def model(self, run: Run):
        return self._model_for(run.scenario.robot)


def summarize(task: int, runs: list[Run], ctx: Context) -> TaskSummary:
    summary = TaskSummary(task=task)
    for r in runs:
        rep = r.scenario.report
        summary.runs.append(
            {
                "scenario": r.scenario.name,
                "title": r.scenario.title,
                "report_figure": rep.get("figure"),
                "claim": rep.get("claim"),
                "stated": plain(rep.get("stated", {})),
                "loop_seconds": plain(r.wall_seconds),
                "steps": r.scenario.n_steps,
                "dt": r.scenario.dt,
            }
        )
    fn = TASKS.get(task)
    if fn is not None:
        try:
            summary.checks = fn(runs, ctx)
        except KeyError as exc:  # a task whose comparison run was not part of this report
            summary.checks = [
                Check(
                    what="task comparison",
                    ours=None,
                    report=None,
                    verdict="differs",
                    reason=f"incomplete: {exc.args[0]}",
                )
            ]
    return summary
