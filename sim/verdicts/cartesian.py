"""Cartesian impedance (Tasks 8, 9): reaching a reachable and an unreachable
target, det J at rest against the report's printed Jacobians, and the step
response classes of three impedance gain sets."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..run import simulate
from .check import check
from .response import classify, tcp_metric
from .runs import stated
from .tolerances import FINAL_POSITION_TOL_M

# Ours: det J agrees with the report's value (printed to 4 decimals, Figures
# 3.12/3.13) within 5 units of its last digit, which also covers the rounding of
# the printed J entries it is the determinant of.
DET_TOL = 5e-4
# Ours: Task 9's what-if, run when the "oscillatory" gains do not oscillate, to
# name the cause: the same run with this fraction of the plant's joint friction.
WHAT_IF_FRICTION_FRACTION = 0.1

CARTESIAN_KINDS = {"oscillatory": ("oscillatory",), "over": ("overdamped",)}
_ORDINALS = {2: "half", 3: "third", 4: "quarter", 5: "fifth", 10: "tenth"}


def fraction_words(f: float) -> str:
    """A fraction in words, e.g. 0.1 as "a tenth"; one without a word is written as a factor ("0.3 times")."""
    n = round(1.0 / f)
    return f"a {_ORDINALS[n]}" if n in _ORDINALS and math.isclose(n * f, 1.0) else f"{f:g} times"


def task_8(runs, ctx):
    out = []
    for r in runs:
        tr, st = r.trajectory, stated(r)
        jac = ctx.model(r).jacobian(tr.q[-1])
        det = float(np.linalg.det(jac))
        finite = bool(np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.tau)))
        err = float(np.linalg.norm(tr.pose[-1, :2] - r.gains.x_d))
        reach = float(sum(link.length for link in r.scenario.robot.links))
        if np.linalg.norm(r.gains.x_d) < reach:
            out.append(
                check(
                    f"{r.scenario.name}: final TCP error (m)",
                    err,
                    0.0,
                    err < FINAL_POSITION_TOL_M,
                    f"TCP {err:.3g} m from x_d",
                )
            )
        else:
            dist = float(np.linalg.norm(tr.pose[-1, :2]))
            out.append(
                check(
                    f"{r.scenario.name}: no NaN; TCP distance from the base at rest (m)",
                    {"finite": finite, "tcp_distance": dist, "final_m_exact": tr.manipulability[-1]},
                    "no instability",
                    finite,
                    "the run produced non-finite values",
                    f"the arm stretches towards x_d and stops at the reach {reach:.3g} m, at the "
                    f"singularity (m = {tr.manipulability[-1]:.2g}): there J^T maps the remaining "
                    "radial spring force K (x_d - x) to zero torque, so nothing blows up; J^T-based "
                    "impedance never inverts J",
                )
            )
        stated_det, printed = st["det_jacobian"], np.array(st["jacobian"])
        printed_det = float(np.linalg.det(printed))
        # Rows x, y of J hold -y and x of the TCP in column 1: the printed matrix says where its TCP was.
        printed_tcp = [float(printed[1, 0]), float(-printed[0, 0])]
        links = r.scenario.robot.links
        l1l2 = float(links[0].length * links[1].length)
        why = (
            f"ours {det:.4f} at q = {np.degrees(tr.q[-1]).round(1).tolist()} deg, TCP "
            f"{tr.pose[-1, :2].round(4).tolist()}; the report's printed J has det {printed_det:.4f} "
            f"(= l1 l2 sin q2, q2 = {np.degrees(np.arcsin(np.clip(printed_det / l1l2, -1, 1))):.1f} deg or its "
            f"supplement) and TCP {np.round(printed_tcp, 4).tolist()}"
        )
        if abs(printed_det - stated_det) > DET_TOL:
            why += f"; its stated det {stated_det} does not match its own matrix (docs/errata.md erratum 2)"
        if np.linalg.norm(r.gains.x_d) < reach:
            why += ": the same TCP, another point of the redundant arm's self-motion manifold"
        else:
            why += (
                f": {np.linalg.norm(np.subtract(printed_tcp, r.gains.x_d)):.2f} m from x_d, so the printed "
                "state is not the arm at rest reaching for the target"
            )
        out.append(
            check(
                f"{r.scenario.name}: det J ({jac.shape[0]}x{jac.shape[1]}, rows x y phi) at rest",
                det,
                stated_det,
                abs(det - stated_det) < DET_TOL,
                why,
            )
        )
    return out


def task_9(runs, ctx):
    checks = classify(runs, tcp_metric, CARTESIAN_KINDS)
    for c, r in zip(checks, runs):
        if c.verdict == "differs" and stated(r)["response"] == "oscillatory":
            light = simulate(
                dataclasses.replace(r.scenario, joint_damping=WHAT_IF_FRICTION_FRACTION * r.scenario.joint_damping)
            )
            swings = tcp_metric(light)["crossings"]
            c.reason += (
                f"; the plant's joint friction {r.scenario.joint_damping.tolist()} N m s/rad "
                f"(SPEC's default; the report gives none) damps it: with "
                f"{fraction_words(WHAT_IF_FRICTION_FRACTION)} of it the same gains cross the target "
                f"{swings} times"
            )
    return checks
