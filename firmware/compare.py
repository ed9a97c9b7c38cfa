"""Firmware (float, under QEMU) versus host (double): every output, every step.

The tolerance of each entry is its rigorous float rounding-error bound from
firmware.rounding_bound (the module docstring says why a bound and how it is
derived); |firmware - host| <= bound must hold everywhere. Two consistency
checks make sure the bound belongs to the code that ran: the host's double
results must agree with the bound's own exact evaluation far inside the
bound, and both runs must print the same steps and labels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .outputs import DriverOutput
from .rounding_bound import LabelBound

# The host's double error is 2^-29 of the float bound; allow it on top.
HOST_SHARE = 2.0**-20
# Host vs the bound's exact tree evaluation (both double): must agree to a
# small fraction of the float bound, else the bound is for another function.
HOST_CONSISTENCY = 1e-3
DOUBLE_NOISE = 1e-12  # absolute slack for entries whose float bound is ~0


@dataclass
class LabelResult:
    label: str
    entries: int = 0
    max_abs_error: float = 0.0
    max_ratio: float = 0.0  # max |fw - host| / bound over entries with bound > 0
    worst: str = ""
    ambiguous_steps: int = 0
    failures: list[str] = field(default_factory=list)


@dataclass
class Comparison:
    origin: str
    labels: dict[str, LabelResult]
    problems: list[str]  # structural problems (missing lines, headers)

    @property
    def failures(self) -> list[str]:
        out = list(self.problems)
        for r in self.labels.values():
            out.extend(r.failures)
        return out

    @property
    def ok(self) -> bool:
        return not self.failures

    @property
    def entries(self) -> int:
        return sum(r.entries for r in self.labels.values())


def _describe(label, step, i, fw, host, bound) -> str:
    return f"{label} step {step} entry {i}: firmware {fw!r} host {host!r} |diff| {abs(fw - host):.3g} bound {bound:.3g}"


def compare_runs(
    fw: DriverOutput, host: DriverOutput, bounds: dict[str, LabelBound], max_failures_per_label: int = 5
) -> Comparison:
    problems = []
    for key in ("robot", "dof", "steps"):
        if fw.header.get(key) != host.header.get(key):
            problems.append(f"header {key}: firmware {fw.header.get(key)!r}, host {host.header.get(key)!r}")
    if fw.real_bytes != 4:
        problems.append(f"firmware real_bytes={fw.real_bytes}: the target build is not single precision")
    if host.real_bytes != 8:
        problems.append(f"host real_bytes={host.real_bytes}: the reference is not double precision")
    missing = sorted(set(host.values) - set(fw.values))
    extra = sorted(set(fw.values) - set(host.values))
    if missing:
        problems.append(f"{len(missing)} outputs printed by the host but not the firmware, first {missing[0]}")
    if extra:
        problems.append(f"{len(extra)} outputs printed by the firmware but not the host, first {extra[0]}")
    unknown = [lab for lab in host.labels() if lab not in bounds]
    if unknown:
        problems.append(f"no rounding bound for labels {unknown}")

    results: dict[str, LabelResult] = {}
    for label in host.labels():
        if label not in bounds:
            continue
        res = results[label] = LabelResult(label)
        b = bounds[label]
        steps_h, vh = host.series(label)
        steps_f, vf = fw.series(label)
        if not (np.array_equal(steps_h, b.steps) and np.array_equal(steps_f, b.steps)):
            problems.append(
                f"{label}: steps differ between host ({steps_h.size}), firmware ({steps_f.size}) "
                f"and bound ({b.steps.size})"
            )
            continue
        if vh.shape != b.values.shape or vf.shape != b.values.shape:
            problems.append(f"{label}: widths differ: host {vh.shape}, firmware {vf.shape}, bound {b.values.shape}")
            continue
        res.entries = vh.size
        res.ambiguous_steps = int(np.count_nonzero(b.ambiguous))

        def fail(msg):
            if len(res.failures) < max_failures_per_label:
                res.failures.append(msg)
            elif len(res.failures) == max_failures_per_label:
                res.failures.append(f"{label}: more failures not listed")

        # 1. the host reference is the function the bound was computed for
        host_dev = np.abs(vh - b.values)
        bad = ~(host_dev <= HOST_CONSISTENCY * b.bounds + DOUBLE_NOISE * np.maximum(1.0, np.abs(b.values)))
        for k, i in zip(*np.nonzero(bad)):
            fail(
                f"{label} step {b.steps[k]} entry {i}: host double {vh[k, i]!r} differs from the "
                f"derivation's value {b.values[k, i]!r} by {host_dev[k, i]:.3g} (float bound {b.bounds[k, i]:.3g})"
            )
        # 2. the firmware within the rounding bound of the host
        diff = np.abs(vf - vh)
        unbounded = ~np.isfinite(b.bounds)
        for k, i in zip(*np.nonzero(unbounded)):
            fail(
                f"{label} step {b.steps[k]} entry {i}: rounding bound is unbounded (a denominator's error "
                f"reaches its value): the float result cannot be vouched for"
            )
        limit = b.bounds * (1.0 + HOST_SHARE) + DOUBLE_NOISE * np.abs(vh) * HOST_SHARE
        bad = ~(diff <= limit) & ~unbounded
        for k, i in zip(*np.nonzero(bad)):
            fail(_describe(label, b.steps[k], i, vf[k, i], vh[k, i], b.bounds[k, i]))
        finite = np.isfinite(diff)
        if np.any(finite):
            res.max_abs_error = float(np.max(diff[finite]))
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(b.bounds > 0, diff / b.bounds, np.where(diff > 0, np.inf, 0.0))
            k, i = np.unravel_index(np.argmax(np.where(finite, ratio, -1.0)), ratio.shape)
            res.max_ratio = float(ratio[k, i])
            res.worst = (
                f"step {b.steps[k]} entry {i}: |diff| {diff[k, i]:.3g} of bound {b.bounds[k, i]:.3g} "
                f"(value {vh[k, i]:.6g})"
            )
    return Comparison(origin=fw.origin, labels=results, problems=problems)
