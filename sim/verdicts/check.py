"""One check of a task: our number, the report's, the verdict and its reason."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIGNIFICANT_DIGITS = 6  # ours: numbers in summary.json are rounded to this many digits

# Verdict kinds besides "matches" and "differs" (a Check's verdict field):
UNDETERMINED = "undetermined by the task"  # the report's number is one of a set the task leaves open
NO_CLAIM = "no claim in the report"  # the report states no result; the check states what our scenario shows
DEPENDS_ON_GAINS = "depends on the gains"  # holds for some gains and not others (the reason says which)
FAILS_OUR_BOUND = "fails our bound"  # no claim in the report, and our scenario misses our own bound
VERDICT_KINDS = {
    "matches": "our number agrees with the report's statement within the stated tolerance",
    "differs": "our number disagrees with the report's statement; the reason says why",
    UNDETERMINED: "the task does not determine the number: the report's is one of a set of outcomes, shown",
    NO_CLAIM: "the report gives no result to compare with; the reason states what our scenario shows",
    DEPENDS_ON_GAINS: "the statement holds for some controller gains and not for others; the reason gives the bound",
    FAILS_OUR_BOUND: "the report gives no result; our scenario misses the bound we set for it",
}


@dataclass
class Check:
    what: str
    ours: object
    report: object
    verdict: str
    reason: str = ""


def check(what, ours, report, ok: bool, reason_if_not: str, reason_if_ok: str = "") -> Check:
    return Check(
        what=what,
        ours=plain(ours),
        report=plain(report),
        verdict="matches" if ok else "differs",
        reason=reason_if_ok if ok else reason_if_not,
    )


def plain(v):
    """JSON-friendly: numpy to lists/floats, floats rounded to SIGNIFICANT_DIGITS."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return plain(v.tolist())
    if isinstance(v, (float, np.floating)):
        return float(f"{float(v):.{SIGNIFICANT_DIGITS}g}")
    if isinstance(v, np.integer):
        return int(v)
    return v
