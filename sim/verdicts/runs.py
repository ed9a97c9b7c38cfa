"""Reading a task's runs: the report's stated values, a run by name, and the
run's own numbers written as the explanations print them."""

from __future__ import annotations

import numpy as np

from ..run import Run


def stated(run: Run) -> dict:
    return run.scenario.report.get("stated", {}) or {}


def by_suffix(runs: list[Run], suffix: str) -> Run:
    for r in runs:
        if r.scenario.name.endswith(suffix):
            return r
    raise KeyError(f"no run named *{suffix} among {[r.scenario.name for r in runs]}")


def wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def gain_text(matrix) -> str:
    """A gain as the explanations write it: "0" when zero, "c I" when c times the
    identity, otherwise its rows."""
    m = np.asarray(matrix, dtype=float)
    if not m.any():
        return "0"
    if np.array_equal(m, m[0, 0] * np.eye(m.shape[0])):
        return f"{m[0, 0]:g} I"
    return str(m.tolist())


def uniform_text(vector) -> str:
    """A per-joint value written once when every joint has it, otherwise as a list."""
    v = np.asarray(vector, dtype=float)
    return f"{v[0]:g}" if np.all(v == v[0]) else str(v.tolist())


_WORDS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")


def count_words(n: int) -> str:
    """A small count in words ("one"), as the explanations write it; digits beyond ten."""
    return _WORDS[n] if 0 <= n < len(_WORDS) else str(n)
