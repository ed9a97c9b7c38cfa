"""Joint-space regulation (Tasks 4-7): gravity compensation holds, PD step
responses, the steady-state error without gravity compensation, and the
square-root damping design's K_d tables."""

from __future__ import annotations

import numpy as np

from .check import check
from .response import classify, joint_metric
from .runs import stated

HOLD_BOUND_RAD = 1e-6  # ours: Task 4's gravity compensation keeps q at q0 within this (rounding level)
STEADY_STATE_ERROR_MIN_DEG = 1.0  # ours: Task 6's settled |q - q_d| counts as "a steady-state error" above this
GRAVITY_OFFSET_TOL_RAD = 1e-6  # ours: Task 6's settled error equals -K_p^-1 g(q_ss) within this
TABLE_DECIMALS = 2  # the report prints Task 7's K_d tables with two decimals (Figures 3.8-3.10)
# A printed entry agrees with the model within one unit of its last digit: the
# report's zeta = 1.8 table has entries off by one unit (docs/errata.md erratum 1).
TABLE_TOL = 10.0**-TABLE_DECIMALS
WELL_DAMPED_RUN = "task05_pd_well_damped"  # Task 6's torque is compared with this gravity-compensated run

JOINT_KINDS = {"oscillatory": ("underdamped",), "over": ("overdamped",)}


def task_4(runs, ctx):
    out = []
    for r in runs:
        dev = np.abs(r.trajectory.q - r.scenario.q0).max()
        out.append(
            check(
                "largest |q - q0| over the run (rad)",
                dev,
                stated(r)["q_steady_deg"],
                dev < HOLD_BOUND_RAD,
                f"drifted {dev:.3g} rad from q0",
            )
        )
    return out


def task_5(runs, ctx):
    return classify(runs, joint_metric, JOINT_KINDS)


def task_6(runs, ctx):
    out = []
    for r in runs:
        tr = r.trajectory
        q_ss = tr.q[-1]
        predicted = -np.linalg.solve(r.gains.K_p, ctx.model(r).gravity_torque(q_ss))
        error = q_ss - r.gains.q_d
        gap = np.abs(error - predicted).max()
        out.append(
            check(
                "steady-state error q_ss - q_d (deg) against -K_p^-1 g(q_ss)",
                {"error_deg": np.degrees(error), "minus_Kp_inv_g_deg": np.degrees(predicted), "gap_rad": gap},
                "a steady-state error",
                np.abs(error).max() > np.radians(STEADY_STATE_ERROR_MIN_DEG) and gap < GRAVITY_OFFSET_TOL_RAD,
                f"error {np.degrees(np.abs(error).max()):.3g} deg, gap to K_p^-1 g = {gap:.3g} rad",
            )
        )
        compensated = ctx.runs.get(WELL_DAMPED_RUN)
        if compensated is not None:
            rms6 = float(np.sqrt(np.mean(tr.tau**2)))
            rms5 = float(np.sqrt(np.mean(compensated.trajectory.tau**2)))
            out.append(
                check(
                    "rms torque (N m), without vs with gravity compensation "
                    f"(Task {compensated.scenario.task} well-damped)",
                    [rms6, rms5],
                    "torque demand increases",
                    rms6 > rms5,
                    f"rms torque {rms6:.3g} N m is not above {rms5:.3g} N m",
                )
            )
    return out


def _other_tables_say(run, others, i: int, j: int) -> str:
    """What the other zetas' printed tables, scaled to this run's zeta (K_d is
    linear in zeta), say about entry (i, j): whether they confirm the model."""
    zeta, model = stated(run)["zeta"], float(run.gains.K_d[i, j])
    agree = []
    for o in others:
        z = stated(o)["zeta"]
        scale = zeta / z
        if abs(np.array(stated(o)["K_d"])[i, j] * scale - model) <= TABLE_TOL * scale:
            agree.append(f"{z:g}")
    if agree and len(agree) == len(others):
        return (
            f"docs/errata.md erratum 1: a typo; the zeta = {' and '.join(agree)} tables scale to "
            f"{model:.{TABLE_DECIMALS}f}"
        )
    return "the other zetas' tables do not all confirm the model's value"


def task_7(runs, ctx):
    out = []
    for r in runs:
        st = stated(r)
        table = np.array(st["K_d"])
        diff = np.abs(r.gains.K_d - table)
        bad = [(int(i), int(j)) for i, j in zip(*np.nonzero(diff > TABLE_TOL))]
        others = [o for o in runs if o is not r]
        reasons = "; ".join(
            f"entry ({i + 1},{j + 1}): report {table[i, j]:.{TABLE_DECIMALS}f}, model "
            f"{r.gains.K_d[i, j]:.{TABLE_DECIMALS + 2}f} ({_other_tables_say(r, others, i, j)})"
            for i, j in bad
        )
        out.append(
            check(f"zeta = {st['zeta']}: K_d table ({TABLE_DECIMALS} decimals)", r.gains.K_d, table, not bad, reasons)
        )
    out += classify(runs, joint_metric, JOINT_KINDS)
    return out
