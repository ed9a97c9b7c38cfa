"""A task's summary: its runs' descriptions and its checks, from the task's
verdict function (one per report task, in the family modules), then the
friction-sensitive checks of friction.EXTRA_CHECKS; sim/friction.py attaches
the task's friction part (its checks at each plant friction b)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from ..run import Run
from . import cartesian, free_motion, friction, joint, nullspace, observer, singularity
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


TASK_VERDICT_RULE = (
    '"differs" when one of its checks differs; "matches" when all match; otherwise the other kind its '
    'non-matching checks share (e.g. "undetermined by the task", "no claim in the report"), or those '
    'kinds joined with " / " when they are several'
)


def task_verdict(verdicts) -> str:
    """A task's verdict from its checks' verdicts: TASK_VERDICT_RULE."""
    kinds = list(dict.fromkeys(verdicts))
    if "differs" in kinds:
        return "differs"
    others = [k for k in kinds if k != "matches"]
    return " / ".join(others) if others else "matches"


@dataclass
class TaskSummary:
    task: int
    runs: list[dict] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)
    friction: dict | None = None  # the task's checks at each plant friction b (sim/friction.py)

    @property
    def verdict(self) -> str:
        return task_verdict(c.verdict for c in self.checks)

    def to_json(self) -> dict:
        out = {
            "task": self.task,
            "verdict": self.verdict,
            "reason": "; ".join(c.reason for c in self.checks if c.verdict != "matches"),
            "checks": [asdict(c) for c in self.checks],
            "runs": self.runs,
        }
        if self.friction is not None:
            out["friction"] = self.friction
        return out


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
    fns = ((TASKS[task],) if task in TASKS else ()) + friction.EXTRA_CHECKS.get(task, ())
    for fn in fns:
        try:
            summary.checks += fn(runs, ctx)
        except KeyError as exc:  # a task whose comparison run was not part of this report
            summary.checks.append(
                Check(
                    what="task comparison",
                    ours=None,
                    report=None,
                    verdict="differs",
                    reason=f"incomplete: {exc.args[0]}",
                )
            )
    return summary
