"""Nullspace damping (Task 16): the self-motion settles sooner with damping,
the nullspace torque's TCP interference, the TCP path with and without it
(the report's law with both projectors, and the operational-space law), and
where the joints end up."""

from __future__ import annotations

import numpy as np

from .. import analysis
from .check import check
from .runs import by_suffix, count_words, gain_text, wrap_deg
from .tolerances import FINAL_ANGLE_TOL_DEG

SELF_MOTION_SPEED = 0.01  # ours: rad/s; below this the self-motion (|dq| in ker J) counts as settled
NULLSPACE_TASK = 16  # the report's task number these verdicts are for
TASK16_TCP_BOUND = 1e-3  # m: issue 4's bound on the TCP paths' difference with / without damping
# Ours: m/s^2. J M^-1 N tau_0 vanishes identically for the dynamic projector, so
# "no interference" is rounding level; the static projector's must be clearly above it.
NO_INTERFERENCE_ACC = 1e-10
INTERFERENCE_ACC = 1e-6

# Task 16's pairs of runs, with and without nullspace damping: (label, with, without) name suffixes.
TASK16_PAIRS = (
    ("report's law, dynamic projector", "_with_nullspace_damping", "_without_nullspace_damping"),
    ("report's law, static projector", "_with_static_nullspace_damping", "_without_nullspace_damping"),
    ("operational-space law", "_operational_space_damped", "_operational_space_undamped"),
)


def task16_tcp_gaps(runs) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, t, TCP distance between the runs with and without damping) per pair present."""
    task16 = [r for r in runs if r.scenario.task == NULLSPACE_TASK]
    out = []
    for label, with_, without in TASK16_PAIRS:
        try:
            a, b = by_suffix(task16, with_), by_suffix(task16, without)
        except KeyError:
            continue
        out.append((label, a.trajectory.t, analysis.tcp_gap(a.trajectory, b.trajectory)))
    return out


def task_16(runs, ctx):
    out = []
    base = by_suffix(runs, "without_nullspace_damping")
    model = ctx.model(base)
    settle = {}
    for r in runs:
        speed = analysis.self_motion_speed(r.trajectory, model)
        settle[r.scenario.name] = analysis.last_time_above(r.trajectory.t, speed, SELF_MOTION_SPEED)
    for name in ("_with_nullspace_damping", "_with_static_nullspace_damping"):
        r = by_suffix(runs, name)
        acc = float(analysis.nullspace_tcp_acceleration(r.trajectory, model).max())
        gap = analysis.tcp_gap(r.trajectory, base.trajectory)
        diff, t_diff = float(gap.max()), float(r.trajectory.t[gap.argmax()])
        out.append(
            check(
                f"{name}: self-motion settles (|dq| in ker J < {SELF_MOTION_SPEED} rad/s) at t (s), vs without",
                [settle[r.scenario.name], settle[base.scenario.name]],
                "converges faster",
                settle[r.scenario.name] < settle[base.scenario.name],
                "the nullspace motion does not settle sooner",
            )
        )
        dynamic = "static" not in name
        out.append(
            check(
                f"{name}: max |J M^-1 (tau - tau_impedance)| over every step (m/s^2)",
                acc,
                "no TCP interference" if dynamic else "(static projector: interferes)",
                acc < NO_INTERFERENCE_ACC if dynamic else acc > INTERFERENCE_ACC,
                "the nullspace torque accelerates the TCP" if dynamic else "static projector shows no interference",
            )
        )
        start = float(np.linalg.norm(base.trajectory.pose[0, :2] - base.gains.x_d))
        why = f"{diff * 1e3:.0f} mm at t = {t_diff:.2f} s, not under {TASK16_TCP_BOUND * 1e3:g} mm: " + (
            "N tau_0 adds no TCP acceleration at any instant, but it changes dq within ker J, and the "
            "dq-dependent Coriolis/centripetal terms, the configuration-dependent task inertia and the "
            "plant's joint friction then move the TCP "
            f"differently during the {start:.1f} m transient (velocity coupling; the TCP difference "
            "starts one order of t later than the joints'); docs/errata.md, erratum 12"
            if dynamic
            else f"this projector also accelerates the TCP directly (up to {acc:.3g} m/s^2)"
        )
        out.append(
            check(
                f"{name}: largest TCP path difference to the run without (m, at t s)",
                [diff, t_diff],
                "TCP unaffected",
                diff < TASK16_TCP_BOUND,
                why,
            )
        )
    out += _operational_space(runs, model, settle, base)
    # "the joint angles converge smoothly to their desired values": x_d = FK(q_d)
    # fixes only as many joint degrees of freedom as the task has; damping stops
    # the self-motion wherever the path leaves it, and nothing pulls it to q_d.
    r = by_suffix(runs, "_with_nullspace_damping")
    q_end = wrap_deg(np.degrees(r.trajectory.q[-1]))
    q_d = np.degrees(r.gains.q_d)
    err = float(np.abs(wrap_deg(q_end - q_d)).max())
    tcp_err = float(np.linalg.norm(r.trajectory.pose[-1, :2] - r.gains.x_d))
    task_dim = len(r.gains.x_d)
    free_dof = r.trajectory.dof - task_dim
    out.append(
        check(
            "_with_nullspace_damping: joint angles at t_end (deg), vs q_d",
            q_end.tolist(),
            [float(v) for v in q_d],
            err < FINAL_ANGLE_TOL_DEG,
            f"{err:.0f} deg from q_d, with the TCP {tcp_err * 1e3:.2f} mm from x_d = FK(q_d) and the "
            f"self-motion at rest: a {task_dim}-D task leaves {count_words(free_dof)} joint DOF free, "
            "damping stops it where the transient leaves it, nothing pulls it to q_d; docs/errata.md, "
            "erratum 13",
        )
    )
    return out


def _operational_space(runs, model, settle, report_base) -> list:
    """The same start and gains under operational_space_control (an extension): the law
    that cancels the task inertia and the velocity terms, with and without D_null."""
    damped, undamped = by_suffix(runs, "_operational_space_damped"), by_suffix(runs, "_operational_space_undamped")
    report_damped = by_suffix(runs, "_with_nullspace_damping")
    acc = float(analysis.nullspace_tcp_acceleration(damped.trajectory, model).max())
    gap = analysis.tcp_gap(damped.trajectory, undamped.trajectory)
    report_gap = analysis.tcp_gap(report_damped.trajectory, report_base.trajectory)
    diff, t_diff = float(gap.max()), float(damped.trajectory.t[gap.argmax()])
    dt_ms = damped.scenario.dt * 1e3
    s_d, s_u = settle[damped.scenario.name], settle[undamped.scenario.name]
    d_null = f"D_null = {gain_text(damped.gains.D_null)} vs {gain_text(undamped.gains.D_null)}"
    return [
        check(
            "operational-space law: max |J M^-1 (tau - tau_task)| over every step (m/s^2)",
            acc,
            "no TCP interference",
            acc < NO_INTERFERENCE_ACC,
            "the nullspace torque accelerates the TCP",
        ),
        check(
            f"operational-space law: largest TCP path difference, {d_null} (m, at t s)",
            [diff, t_diff],
            "TCP unaffected",
            diff < TASK16_TCP_BOUND,
            f"{diff * 1e3:.1f} mm at t = {t_diff:.2f} s ({report_gap.max() / diff:.0f}x less than the report's "
            f"law): the law decouples the TCP in continuous time; what is left is the torque held over each "
            f"{dt_ms:g} ms step, O(dt) (it halves with dt: tests/test_sim_nullspace.py)",
        ),
        check(
            "operational-space law: self-motion settles (|dq| in ker J < "
            f"{SELF_MOTION_SPEED} rad/s) at t (s), with vs without D_null",
            [s_d, s_u],
            "converges faster",
            s_d < s_u,
            "with the TCP decoupled, the self-motion's own dynamics settle it as fast without D_null",
        ),
    ]
