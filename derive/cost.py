"""What a derivation costs before it starts: an estimate of its wall time, and the policy.

The time of `python -m derive` grows faster than exponentially with the link
count: each added link multiplies it by a factor that itself grows (derivation
only, 4 -> 5 links: x2.3, 5 -> 6: x2.5; with generation, dominated by CSE,
5 -> 6: x4.7). The model is log t = a n^2 + b n + c, fitted (minimax in log t)
to one run each of the planar 2..6-link robots of docs/derivation_cost.md,
measured with

    PYTHONHASHSEED=0 /usr/bin/time .venv/bin/python -m derive --robot planarN.yaml [--out DIR]

on a shared 2-core Intel Xeon: the whole command, interpreter start included.
It fits the measurements within 1.5 % (derivation) and 13 % (with generation);
beyond 6 links it is an extrapolation, good for the order of magnitude that
the policy needs (the first table, before the regressors joined the model,
predicted a 7-link derivation as 32 s and measured 31.8 s).

Policy: over WARN_SECONDS one warning line, then the run; over REFUSE_SECONDS
one error line and exit status 2 before any work, unless --allow-slow.
"""

from __future__ import annotations

import math
import sys

WARN_SECONDS = 60.0
REFUSE_SECONDS = 600.0

# (a, b, c) of log(seconds) = a n^2 + b n + c, from the table in docs/derivation_cost.md.
DERIVE_ONLY = (0.04990, 0.3803, -1.376)  # python -m derive --robot FILE
DERIVE_AND_GENERATE = (0.1199, -0.003430, 0.9249)  # python -m derive --robot FILE --out DIR


def estimate_seconds(links: int, generate: bool = True) -> float:
    """Estimated wall time of `python -m derive` for an n-link planar robot, with or without --out."""
    a, b, c = DERIVE_AND_GENERATE if generate else DERIVE_ONLY
    return math.exp(min(a * links * links + b * links + c, 700.0))  # no overflow for absurd n


def _duration(seconds: float) -> str:
    if seconds < 100:
        return f"{seconds:.0f} s"
    for unit, size in (("days", 86400.0), ("hours", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds:.3g} s (about {seconds / size:.3g} {unit})"
    return f"{seconds:.0f} s"


def admit(robot, generate: bool, allow_slow: bool, stream=None) -> bool:
    """Whether to start the derivation of robot; prints the warning or the refusal (one line)."""
    stream = sys.stderr if stream is None else stream
    seconds = estimate_seconds(robot.dof, generate)
    what = "derivation and generation" if generate else "derivation"
    estimate = f"{robot.source}: links: {robot.dof} links: {what} estimated {_duration(seconds)}"
    if seconds > REFUSE_SECONDS and not allow_slow:
        print(
            f"error: {estimate}, over the {REFUSE_SECONDS:.0f} s limit (docs/derivation_cost.md); "
            f"pass --allow-slow to run it anyway",
            file=stream,
        )
        return False
    if seconds > WARN_SECONDS:
        print(f"warning: {estimate} (docs/derivation_cost.md)", file=stream, flush=True)
    return True
