"""Plant friction (issue 12): the report gives no joint friction, our headline runs
use the robot file's b = 1 N m s/rad; sim/friction.py runs the tasks again at other b.
This module holds what turns those runs into verdicts:

- the checks of the report's friction-sensitive statements the family modules do
  not make: Task 2's settling (when the free fall settles) and Task 3's peak "at
  second 5" (EXTRA_CHECKS, appended to the task's checks by summary.summarize, so
  they run in the headline report and at every b of the sweep);
- the reading of one claim across b ("holds for every b", "depends on the plant's
  friction (holds for b <= X of those run)", "fails for every b": `reading`);
- which tasks move with b (`movement`), and the friction part of a task's summary
  (`friction_part`): per claim our number and verdict at each b, and its reading.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .. import analysis
from .check import check, plain
from .runs import stated, uniform_text, wrap_deg

B_UNIT = "N m s/rad"

# The friction verdicts of a claim (summary.json "friction" -> "claims" -> "friction_verdict").
HOLDS_EVERY = "holds for every b"
DEPENDS = "depends on the plant's friction"
FAILS_EVERY = "fails for every b"
NOT_EVALUATED = "not evaluated"
FRICTION_KINDS = {
    HOLDS_EVERY: "the check matches the report at every plant friction b run",
    DEPENDS: (
        "the check matches at some b and not at others; 'holds_for' says where (b <= X, b >= X, "
        "X <= b <= Y, or the b values when they form no interval), among the b values run"
    ),
    FAILS_EVERY: "the check differs from the report at every b run",
    NOT_EVALUATED: "the check could not be evaluated at any b (its runs failed or it is conditional)",
}

# ---------------------------------------------------------------- Tasks 2 and 3: the report's text on the swing

SETTLE_BAND_DEG = 1.0  # ours (issue 12's band): the free fall has settled once every joint stays this close to q_steady
# The report, 3.1.2 (Task 3): "when the end-effector position reaches its peak (e.g., at second 5), the
# corresponding velocities drop to zero": the only time the report gives for the free fall.
REPORT_PEAK_S = 5.0
PEAK_TIME_TOL_S = 0.5  # ours: the report writes a whole second; a maximum of x within half a second rounds to it


# Ours: a settling time counts when the run then stays in the band at least this long (a swing that
# passes through the band in the run's last seconds has not settled); three swings of the free fall.
SETTLED_HOLD_S = 5.0


def settling_time(run, band_deg: float = SETTLE_BAND_DEG) -> float | None:
    """First time after which every joint stays within band_deg of the report's q_steady, to the run's end
    and for at least SETTLED_HOLD_S; None if the run holds no such time."""
    tr = run.trajectory
    dev = np.abs(wrap_deg(np.degrees(tr.q) - np.asarray(stated(run)["q_steady_deg"], float))).max(axis=1)
    t_s = analysis.settle_time(tr.t, dev, band_deg)
    return t_s if t_s is not None and t_s <= tr.t[-1] - SETTLED_HOLD_S else None


def task_2_settling(runs, ctx):
    """When the free fall settles. The report states no time; it states that the arm settles into
    q_steady (Figure 3.1) and, for the same run (Task 3), that the TCP still swings to a peak at second 5."""
    out = []
    for r in runs:
        t_s = settling_time(r)
        b = uniform_text(r.scenario.joint_damping)
        end = float(r.trajectory.t[-1])
        if t_s is None:
            ok, why = (
                False,
                f"at b = {b} {B_UNIT} not within {SETTLE_BAND_DEG:g} deg of q_steady for the last "
                f"{SETTLED_HOLD_S:g} s of the {end:g} s run",
            )
        else:
            ok = t_s > REPORT_PEAK_S
            why = f"at b = {b} {B_UNIT} it settles at {t_s:.3g} s" + (
                f": still swinging at second {REPORT_PEAK_S:g} (Task 3's peak), settled within the {end:g} s run"
                if ok
                else f", before second {REPORT_PEAK_S:g}, where the report's Task 3 still sees the TCP swing to a peak"
            )
        out.append(
            check(
                f"settling time (s): every joint within {SETTLE_BAND_DEG:g} deg of q_steady from then on",
                t_s,
                f"settles (no time stated); still swinging at second {REPORT_PEAK_S:g} (Task 3)",
                ok,
                why,
                why,
            )
        )
    return out


def x_maxima(run) -> np.ndarray:
    """Times of the local maxima of the TCP's x (dx goes from + to -: the row of the smaller |dx|)."""
    tr = run.trajectory
    dx = tr.tcp_velocity[:, 0]
    k = np.nonzero((dx[:-1] > 0) & (dx[1:] < 0))[0]
    k = np.where(np.abs(dx[k + 1]) < np.abs(dx[k]), k + 1, k)
    return tr.t[k]


def task_3_peak(runs, ctx):
    """The report's peak "at second 5": a local maximum of x (dx = 0 there) within PEAK_TIME_TOL_S of it."""
    out = []
    for r in runs:
        tr = r.trajectory
        peaks = x_maxima(r)
        b = uniform_text(r.scenario.joint_damping)
        if peaks.size == 0:
            t_p, x_p, period = None, None, None
            ok, why = False, f"at b = {b} {B_UNIT} x has no local maximum in the run: the arm does not swing"
        else:
            i = int(np.argmin(np.abs(peaks - REPORT_PEAK_S)))
            t_p = float(peaks[i])
            x_p = float(tr.pose[np.searchsorted(tr.t, t_p), 0])
            near = peaks[np.abs(peaks - t_p) < 2 * REPORT_PEAK_S]
            period = float(np.median(np.diff(near))) if near.size > 1 else None
            ok = abs(t_p - REPORT_PEAK_S) <= PEAK_TIME_TOL_S
            every = f"; x peaks every {period:.3g} s while the arm swings" if period else ""
            why = (
                f"at b = {b} {B_UNIT} the maximum of x nearest second {REPORT_PEAK_S:g} is at {t_p:.3f} s "
                f"(x = {x_p:.3g} m), {abs(t_p - REPORT_PEAK_S):.2g} s from it (our tolerance {PEAK_TIME_TOL_S:g} s)"
                + every
            )
        out.append(
            check(
                f"peak of x nearest second {REPORT_PEAK_S:g}: time (s), x (m), period of the maxima (s)",
                [t_p, x_p, period],
                f"peak at second {REPORT_PEAK_S:g}, velocities zero there",
                ok,
                why,
                why,
            )
        )
    return out


EXTRA_CHECKS = {2: (task_2_settling,), 3: (task_3_peak,)}

# ---------------------------------------------------------------- one claim across b


@dataclass(frozen=True)
class Reading:
    kind: str  # one of FRICTION_KINDS
    holds_for: str  # "every b", "b <= 0.1", "b >= 1", "1 <= b <= 3", "b in {0, 3}", "no b", ""
    low: float | None = None  # the interval of b (of those run) where it holds, when it is one
    high: float | None = None


def _b(v: float) -> str:
    return f"{v:g}"


def reading(b_values, holds) -> Reading:
    """Where a claim holds among the b values run. holds[i] is True / False / None (not evaluated at
    b_values[i]). An interval of the sorted b values reads "b <= X" (from the smallest b run),
    "b >= X" (to the largest) or "X <= b <= Y"; anything else lists the b values."""
    pairs = sorted((float(b), h) for b, h in zip(b_values, holds) if h is not None)
    if not pairs:
        return Reading(NOT_EVALUATED, "")
    ok = [h for _, h in pairs]
    bs = [b for b, _ in pairs]
    if all(ok):
        return Reading(HOLDS_EVERY, "every b", bs[0], bs[-1])
    if not any(ok):
        return Reading(FAILS_EVERY, "no b")
    first, last = ok.index(True), len(ok) - 1 - ok[::-1].index(True)
    if all(ok[first : last + 1]):
        lo, hi = bs[first], bs[last]
        if first == 0:
            text = f"b <= {_b(hi)}"
        elif last == len(ok) - 1:
            text = f"b >= {_b(lo)}"
        else:
            text = f"{_b(lo)} <= b <= {_b(hi)}"
        return Reading(DEPENDS, text, lo, hi)
    return Reading(DEPENDS, "b in {" + ", ".join(_b(b) for b, h in pairs if h) + "}")


def reading_reason(r: Reading, b_values, verdicts) -> str:
    """The reading in words, with the b values where the claim fails."""
    fails = [_b(b) for b, v in zip(b_values, verdicts) if v is not None and v != "matches"]
    missing = [_b(b) for b, v in zip(b_values, verdicts) if v is None]
    run = ", ".join(_b(b) for b in b_values)
    if r.kind == HOLDS_EVERY:
        text = f"matches at every b run ({run} {B_UNIT})"
    elif r.kind == FAILS_EVERY:
        text = f"differs at every b run ({run} {B_UNIT})"
    elif r.kind == NOT_EVALUATED:
        text = "evaluated at no b"
    else:
        text = f"holds for {r.holds_for} {B_UNIT} of those run ({run}); differs at b = {', '.join(fails)}"
        if r.low is None:
            text += " (not an interval of b)"
    if missing and r.kind != NOT_EVALUATED:
        text += f"; not evaluated at b = {', '.join(missing)}"
    return text


# ---------------------------------------------------------------- a task's checks across b

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def claim_key(what: str) -> str:
    """A check's identity across b: its text with the numbers in it blanked (some name a time of the run)."""
    return _NUMBER.sub("#", what)


def numbers(v) -> list:
    """The numeric leaves of a check's `ours` (bools and text excluded), None kept as a leaf."""
    if isinstance(v, dict):
        return [x for k in sorted(v) for x in numbers(v[k])]
    if isinstance(v, (list, tuple)):
        return [x for item in v for x in numbers(item)]
    if v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)):
        return [v]
    return []


# Ours: a key number "moves" with b when it changes by more than this fraction of its size
# across the b values run; numbers below ROUNDING_FLOOR in size on both sides are rounding level.
KEY_NUMBER_MOVE = 0.05
ROUNDING_FLOOR = 1e-9


def _relative_move(values: list) -> float:
    """How far a number moves across b, as a fraction of its largest size; inf when it appears
    at one b and is None (never reached, e.g. no settling) at another."""
    if any(v is None for v in values):
        return 0.0 if all(v is None for v in values) else math.inf
    size = max(abs(v) for v in values)
    if size < ROUNDING_FLOOR:
        return 0.0
    return (max(values) - min(values)) / size


def align(b_values, summaries) -> list[dict]:
    """The task's checks lined up across b: [{"key", "what", "checks": [check dict or None per b]}], in the
    order of the first b that has them."""
    rows: dict[str, dict] = {}
    for i, s in enumerate(summaries):
        seen: dict[str, int] = {}
        for c in s["checks"] if s else []:
            base = claim_key(c["what"])
            n = seen.get(base, 0)
            seen[base] = n + 1
            key = f"{base}#{n}" if n else base
            row = rows.setdefault(key, {"key": key, "what": c["what"], "checks": [None] * len(b_values)})
            row["checks"][i] = c
    return list(rows.values())


def movement(b_values, summaries) -> dict:
    """Whether a task's verdicts or key numbers move with b: {"verdicts_move": [what], "largest_move":
    (fraction, what) , "moves": bool}."""
    rows = align(b_values, summaries)
    verdicts_move, largest = [], (0.0, "")
    for row in rows:
        present = [c for c in row["checks"] if c is not None]
        if len({c["verdict"] for c in present}) > 1:
            verdicts_move.append(row["what"])
        leaves = [numbers(c["ours"]) for c in present]
        if leaves and all(len(x) == len(leaves[0]) for x in leaves):
            for j in range(len(leaves[0])):
                m = _relative_move([x[j] for x in leaves])
                if m > largest[0]:
                    largest = (m, row["what"])
        elif leaves:
            largest = (math.inf, row["what"])
    return {
        "verdicts_move": verdicts_move,
        "largest_move": largest,
        "moves": bool(verdicts_move) or largest[0] > KEY_NUMBER_MOVE,
    }


def movement_text(m: dict) -> str:
    frac, what = m["largest_move"]
    parts = []
    if m["verdicts_move"]:
        parts.append(f"the verdict of {len(m['verdicts_move'])} check(s) changes with b")
    if math.isinf(frac):
        parts.append(f"'{what}' is reached at some b and not at others")
    elif frac > 0:
        pct = f"{frac * 100:.0f}" if frac >= 0.1 else f"{frac * 100:.2g}"
        parts.append(f"its numbers move by up to {pct} % of their size across b ('{what}')")
    else:
        parts.append("its numbers do not move with b")
    return "; ".join(parts)


def friction_part(task: int, b_values, summaries, headline_b: float | None, why_swept: str) -> dict:
    """A task's friction reading for summary.json: per claim our number and verdict at each b, and where it holds."""
    claims = []
    for row in align(b_values, summaries):
        verdicts = [c["verdict"] if c else None for c in row["checks"]]
        judged = [v for v in verdicts if v is not None]
        if all(v in ("matches", "differs") for v in judged):
            r = reading(b_values, [None if v is None else v == "matches" for v in verdicts])
            reason = reading_reason(r, b_values, verdicts)
        else:  # a verdict kind that is neither (e.g. "undetermined by the task"): say which b gives which
            kinds = sorted(set(judged))
            same = len(kinds) == 1
            r = Reading(f"{kinds[0]} at every b" if same else DEPENDS, "every b" if same else "")
            reason = "; ".join(f"b = {_b(b)}: {v}" for b, v in zip(b_values, verdicts) if v is not None)
        if headline_b is not None and float(headline_b) in [float(b) for b in b_values]:
            i = [float(b) for b in b_values].index(float(headline_b))
            if verdicts[i] is not None:
                reason += f"; the headline run (b = {_b(headline_b)}): {verdicts[i]}"
        claims.append(
            {
                "what": row["what"],
                "ours": [c["ours"] if c else None for c in row["checks"]],
                "report": next(c["report"] for c in row["checks"] if c),
                "verdicts": verdicts,
                "reasons": [c["reason"] if c else None for c in row["checks"]],
                "friction_verdict": r.kind,
                "holds_for": r.holds_for,
                "holds_interval": [r.low, r.high] if r.low is not None else None,
                "reason": reason,
            }
        )
    errors = {_b(b): s["error"] for b, s in zip(b_values, summaries) if s and s.get("error")}
    part = {
        "task": task,
        "b_values": [float(b) for b in b_values],
        "headline_b": headline_b,
        "why_swept": why_swept,
        "claims": claims,
    }
    if errors:
        part["errors"] = errors
    return plain(part)


def consistent_b(parts: dict, claims: dict) -> dict | None:
    """The b values (of those run) at which every named claim holds: {task: what-fragment}. The report's
    own statements about the free fall (Task 2 settles; Task 3 still swings at second 5) bound its b."""
    sets, used = [], []
    for task, fragment in claims.items():
        part = parts.get(task)
        row = next((c for c in part["claims"] if fragment in c["what"]), None) if part else None
        if row is None:
            return None
        sets.append({b for b, v in zip(part["b_values"], row["verdicts"]) if v == "matches"})
        used.append((task, row, part["b_values"]))
    common = sorted(set.intersection(*sets))
    run = sorted(set.union(*({float(b) for b in bv} for _, _, bv in used)))
    r = reading(run, [b in common for b in run])
    statements = "; ".join(f"Task {t}: '{row['what']}' holds for {row['holds_for'] or 'no b'}" for t, row, _ in used)
    text = (
        f"the report's free fall is consistent with b in {{{', '.join(_b(b) for b in common)}}} {B_UNIT} of those run "
        f"({', '.join(_b(b) for b in run)})"
        if common
        else f"no b run ({', '.join(_b(b) for b in run)} {B_UNIT}) is consistent with all of the report's statements"
    )
    return {"b_consistent": common, "holds_for": r.holds_for, "statements": statements, "text": f"{text}: {statements}"}
