"""One check of a task: our number, the report's, the verdict and its reason."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SIGNIFICANT_DIGITS = 6  # ours: numbers in summary.json are rounded to this many digits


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
