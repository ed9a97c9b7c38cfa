"""Step-response class verdicts (Tasks 5, 7, 9): oscillatory, well/critically
damped or over-damped, decided from crossings of the target and settling."""

from __future__ import annotations

from .. import analysis
from .check import check
from .runs import stated

# Ours: a response that swings across the target (outside the settling band) this
# many times or more oscillates; one crossing is allowed without oscillating (a
# coupled response may overshoot once in one joint).
OSCILLATION_CROSSINGS = 2
# Ours: a well/critically damped or over-damped response overshoots its target by
# no more than this (% of the step, worst coordinate); the report's claims for
# those classes say "without overshoot" / "avoids overshoot", and a damped
# second-order response does not overshoot at all.
NO_OVERSHOOT_PCT = 2.0


def classify(runs, metric, kinds):
    """Each run's response class from its step response: oscillatory when some
    coordinate swings across the target OSCILLATION_CROSSINGS times or more;
    otherwise the fastest settling run is the well/critically damped one and the
    slower ones are over-damped, and neither overshoots by more than
    NO_OVERSHOOT_PCT (one crossing with a large overshoot is not "critically
    damped", whatever the crossings count says)."""
    out = []
    metrics = {r.scenario.name: metric(r) for r in runs}
    finite = [m["settle_time_s"] for m in metrics.values() if m["settle_time_s"] is not None]
    fastest = min(finite) if finite else None
    band_pct = f"{analysis.SETTLE_BAND * 100:g} %"
    for r in runs:
        m = metrics[r.scenario.name]
        kind = stated(r)["response"]
        sw, ov, ts = m["crossings"], m["overshoot_pct"], m["settle_time_s"]
        if kind in kinds["oscillatory"]:
            ok, why = sw >= OSCILLATION_CROSSINGS, f"{sw} crossing(s) of the target: it does not oscillate"
        elif kind in kinds["over"]:
            ok = sw < OSCILLATION_CROSSINGS and (ts is None or (fastest is not None and ts > fastest))
            why = f"{sw} crossing(s), settles {_at(ts)} (fastest run of the task: {_at(fastest)})"
        else:
            ok = sw < OSCILLATION_CROSSINGS and ts is not None and ts == fastest
            why = f"{sw} crossing(s), settles {_at(ts)} (fastest run of the task: {_at(fastest)})"
        if kind not in kinds["oscillatory"] and ov > NO_OVERSHOOT_PCT:
            ok = False
            why += f"; overshoots by {ov:.3g} % of the step (a response called {kind.replace('_', ' ')} does not overshoot)"
        out.append(
            check(
                f"{r.scenario.name}: {kind} (crossings of the target, overshoot %, {band_pct} settling s)",
                [sw, ov, ts],
                kind,
                ok,
                why,
            )
        )
    return out


def _at(t) -> str:
    """A settling time as the reasons write it (None: not within the run)."""
    return "not within the run" if t is None else f"at {t:.4g} s"


def joint_metric(r):
    return analysis.joint_step_response(r.trajectory, r.scenario.q0, r.gains.q_d)


def tcp_metric(r):
    return analysis.tcp_step_response(r.trajectory, r.gains.x_d)
