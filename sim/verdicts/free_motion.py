"""Free motion (Tasks 2, 3): the unactuated arm falls and settles; its joint
angles, TCP pose and TCP velocity at the end of the run."""

from __future__ import annotations

import numpy as np

from .check import check
from .runs import stated, wrap_deg
from .tolerances import FINAL_ANGLE_TOL_DEG, FINAL_POSITION_TOL_M

# Ours: the TCP is at rest at t_end when the largest of |dx|, |dy| (m/s) and
# |dphi| (rad/s) is below this (the report states zero velocity).
SETTLED_TCP_SPEED = 1e-3


def task_2(runs, ctx):
    out = []
    for r in runs:
        q_end = np.degrees(r.trajectory.q[-1])
        want = np.array(stated(r)["q_steady_deg"])
        err = np.abs(wrap_deg(q_end - want)).max()
        out.append(
            check(
                "settled joint angles (deg) at t_end",
                q_end,
                want,
                err < FINAL_ANGLE_TOL_DEG,
                f"settled {err:.3g} deg away from the report's value",
            )
        )
    return out


def task_3(runs, ctx):
    out = []
    for r in runs:
        tr, st = r.trajectory, stated(r)
        xy_err = np.abs(tr.pose[-1, :2] - np.array(st["x_steady"])).max()
        phi_err = abs(wrap_deg(np.degrees(tr.pose[-1, 2]) - st["phi_steady_deg"]))
        speed = np.abs(tr.tcp_velocity[-1]).max()
        out.append(
            check(
                "settled TCP [x, y] (m) and phi (deg)",
                list(tr.pose[-1, :2]) + [np.degrees(tr.pose[-1, 2])],
                st["x_steady"] + [st["phi_steady_deg"]],
                xy_err < FINAL_POSITION_TOL_M and phi_err < FINAL_ANGLE_TOL_DEG,
                f"TCP {xy_err:.3g} m / {phi_err:.3g} deg away from the report's value",
            )
        )
        out.append(
            check(
                "TCP speed at t_end (max of |dx|, |dy|, |dphi|)",
                speed,
                st["dx_steady"],
                speed < SETTLED_TCP_SPEED,
                f"still moving at {speed:.3g}",
            )
        )
    return out
