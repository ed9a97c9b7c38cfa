"""Nullspace damping (Task 16): the self-motion settles sooner with damping,
the nullspace torque's TCP interference, the TCP path with and without it
(the report's law with both projectors, and the operational-space law), and
where the joints end up.

Task 16 gives 3 x 3 joint gains K_p, K_d and a joint target q_d and leaves the
law unstated; two readings are checked. The Cartesian reading (x_d = FK(q_d),
the translational impedance of 2.3.4 plus -N D_null dq: the task16_with*/
without*/operational_space* runs) is errata 12 and 13's. The joint reading
(the joint PD of 2.2.1 + g(q) - N D_null dq, joint_pd_nullspace_damping:
the task16_joint_* runs) is the one under which the report's description of
Figure 3.22 holds for the joint it shows swinging (_joint_reading)."""

from __future__ import annotations

import numpy as np

from .. import analysis
from .check import NO_CLAIM, Check, check, plain
from .response import NO_OVERSHOOT_PCT, OSCILLATION_CROSSINGS
from .runs import by_suffix, count_words, gain_text, wrap_deg
from .tolerances import FINAL_ANGLE_TOL_DEG

SELF_MOTION_SPEED = 0.01  # ours: rad/s; below this the self-motion (|dq| in ker J) counts as settled
NULLSPACE_TASK = 16  # the report's task number these verdicts are for
TASK16_TCP_BOUND = 1e-3  # m: issue 4's bound on the TCP paths' difference with / without damping
# Ours: m/s^2. J M^-1 N tau_0 vanishes identically for the dynamic projector, so
# "no interference" is rounding level; the static projector's must be clearly above it.
NO_INTERFERENCE_ACC = 1e-10
INTERFERENCE_ACC = 1e-6

# Ours, for the joint reading: the TCP acceleration the nullspace torque causes, max |J M^-1 tau_0| over
# the run, relative to the most it could cause, max |J|_2 |M^-1 tau_0| (its joint accelerations reach
# 1e3 rad/s^2, so an absolute bound such as NO_INTERFERENCE_ACC measures the torque's size, not the
# projector): rounding level for the dynamic projector, clearly above it for the static one.
JOINT_NO_INTERFERENCE_REL = 1e-12
JOINT_INTERFERENCE_REL = 1e-6
# The joint reading's runs (name suffixes): D_null = 0, dynamic N, static N.
JOINT_UNDAMPED, JOINT_DAMPED, JOINT_DAMPED_STATIC = "_joint_undamped", "_joint_damped", "_joint_damped_static"
JOINT_LAW = "joint reading (tau = -K_p (q - q_d) - K_d dq + g - N D_null dq)"
CARTESIAN_READING = (
    "under the Cartesian reading x_d = FK(q_d); under the joint reading (joint PD + g - N D_null dq) "
    "see the joint-reading checks"
)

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
            "starts one order of t later than the joints'); docs/errata.md, erratum 12, " + CARTESIAN_READING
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
            "erratum 13, " + CARTESIAN_READING,
        )
    )
    if any(r.scenario.name.endswith(JOINT_DAMPED) for r in runs):  # the joint reading's runs are in the report
        out += _joint_reading(runs, model)
    return out


def _per_joint(r, q0, q_d):
    """Per joint: (overshoot % of the step, crossings of q_d outside the settling band, settling time s or None)."""
    tr, out = r.trajectory, []
    for i, step in enumerate(q_d - q0):
        error = tr.q[:, i] - q_d[i]
        band = analysis.SETTLE_BAND * abs(step)
        overshoot = 100.0 * max(0.0, float((error * np.sign(step)).max())) / abs(step)
        out.append((overshoot, analysis.crossings(error, band), analysis.settle_time(tr.t, error, band)))
    return out


def _latest(times):
    """The last of some settling times; None when one of them does not settle within the run."""
    return None if any(t is None for t in times) else max(times)


def _seconds(t) -> str:
    return "not within the run" if t is None else f"{t:.2f} s"


def _sooner(a, b) -> bool:
    """Settling time a is earlier than b (None: not within the run)."""
    return a is not None and (b is None or a < b)


def _relative_tcp_acceleration(r, model) -> tuple[float, float]:
    """(max |J M^-1 tau_0| / max |J|_2 |M^-1 tau_0|, max |tau_0| N m) over the run, tau_0 = tau - tau_task."""
    tr = r.trajectory
    jt = analysis.translational_jacobians(tr, model)
    ddq = np.linalg.solve(model.mass_matrix(tr.q), tr.tau_nullspace[:, :, None])[:, :, 0]
    possible = float((np.linalg.norm(jt, ord=2, axis=(1, 2)) * np.linalg.norm(ddq, axis=1)).max())
    acc = float(analysis.nullspace_tcp_acceleration(tr, model).max())
    return (acc / possible if possible > 0 else 0.0), float(np.abs(tr.tau_nullspace).max())


def _joint_reading(runs, model) -> list:
    """Task 16 under the joint reading: tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq with the
    report's K_p, K_d, D_null and q_d. The report's Figure 3.22 description, claim by claim: oscillation
    without damping, no overshoot and a much faster settling with it, joints at q_d, no TCP interference;
    and the static projector's run (no claim in the report)."""
    undamped, damped = by_suffix(runs, JOINT_UNDAMPED), by_suffix(runs, JOINT_DAMPED)
    static = by_suffix(runs, JOINT_DAMPED_STATIC)
    q0, q_d = damped.scenario.q0, damped.gains.q_d
    step_deg = np.degrees(q_d - q0)
    lead = int(np.argmax(np.abs(step_deg)))  # the joint with the largest step: the figure's big swing
    name = f"joint {lead + 1} ({step_deg[lead]:+.0f} deg step)"
    band = f"{analysis.SETTLE_BAND * 100:g} %"
    per = {r.scenario.name: _per_joint(r, q0, q_d) for r in (undamped, damped, static)}
    u, d, s = per[undamped.scenario.name], per[damped.scenario.name], per[static.scenario.name]
    d_null = gain_text(damped.gains.D_null)
    out = [
        check(
            f"{JOINT_LAW}, D_null = {gain_text(undamped.gains.D_null)}: {name} overshoot (% of the step) and "
            f"crossings of q_d outside the {band} band",
            [u[lead][0], u[lead][1]],
            "oscillates",
            u[lead][1] >= OSCILLATION_CROSSINGS,
            f"{name} crosses q_d {u[lead][1]} time(s) (overshoot {u[lead][0]:.3g} %): it does not oscillate",
            f"under the joint reading the report's description holds: {name} swings {u[lead][0]:.3g} % past q_d "
            f"and crosses it {u[lead][1]} times (oscillating: {OSCILLATION_CROSSINGS} or more)",
        ),
        check(
            f"{JOINT_LAW}, dynamic N, D_null = {d_null}: {name} overshoot (%) and crossings, vs without",
            [d[lead][0], d[lead][1], u[lead][0], u[lead][1]],
            "without overshoot",
            d[lead][0] <= NO_OVERSHOOT_PCT and d[lead][1] < OSCILLATION_CROSSINGS,
            f"{name} overshoots {d[lead][0]:.3g} % with {d[lead][1]} crossing(s), beyond the "
            f"{NO_OVERSHOOT_PCT:g} % a response without overshoot may have",
            f"under the joint reading the report's description holds: {d[lead][0]:.2g} % instead of "
            f"{u[lead][0]:.3g} % without damping, {d[lead][1]} crossing(s) (within the {NO_OVERSHOOT_PCT:g} % "
            "a response without overshoot may have)",
        ),
    ]
    others = [i for i in range(len(step_deg)) if i != lead]
    over = [i for i in others if d[i][0] > NO_OVERSHOOT_PCT]
    out.append(
        check(
            f"{JOINT_LAW}, dynamic N: overshoot (%) of joints "
            f"{', '.join(str(i + 1) for i in others)} with vs without damping",
            [[d[i][0], u[i][0]] for i in others],
            "without overshoot",
            not over,
            "; ".join(
                f"joint {i + 1} ({step_deg[i]:+.0f} deg step) overshoots {d[i][0]:.3g} % with damping "
                f"({u[i][0]:.3g} % without)"
                for i in over
            )
            + f", beyond the {NO_OVERSHOOT_PCT:g} % a response without overshoot may have: the report's "
            f'"without any overshoot" holds for {name}, not for every joint',
            f"joints {', '.join(str(i + 1) for i in others)} overshoot {', '.join(f'{d[i][0]:.3g}' for i in others)} % "
            f"(within {NO_OVERSHOOT_PCT:g} %)",
        )
    )
    lead_d, lead_u = d[lead][2], u[lead][2]
    all_d, all_u = _latest([x[2] for x in d]), _latest([x[2] for x in u])
    out.append(
        check(
            f"{JOINT_LAW}, dynamic N: {band} settling of {name} and of all joints (s), with vs without",
            [lead_d, lead_u, all_d, all_u],
            "much faster",
            _sooner(lead_d, lead_u) and _sooner(all_d, all_u),
            f"{name} settles at {_seconds(lead_d)} with damping and {_seconds(lead_u)} without "
            f"(all joints: {_seconds(all_d)} vs {_seconds(all_u)}): not sooner",
            f"under the joint reading the report's description holds: {name} settles at {_seconds(lead_d)} "
            f"instead of {_seconds(lead_u)} (all joints: {_seconds(all_d)} instead of {_seconds(all_u)})",
        )
    )
    q_end = wrap_deg(np.degrees(damped.trajectory.q[-1]))
    err = float(np.abs(wrap_deg(q_end - np.degrees(q_d))).max())
    out.append(
        check(
            f"{JOINT_LAW}, dynamic N: final joint angles (deg), vs q_d",
            q_end.tolist(),
            [float(v) for v in np.degrees(q_d)],
            err < FINAL_ANGLE_TOL_DEG,
            f"{err:.3g} deg from q_d (tolerance {FINAL_ANGLE_TOL_DEG:g} deg)",
            f"within {err:.2g} deg of q_d (tolerance {FINAL_ANGLE_TOL_DEG:g} deg): K_p (q - q_d) acts on every "
            "joint, so the joints converge to q_d; docs/errata.md erratum 13 (joints away from q_d) holds only "
            "under the Cartesian reading x_d = FK(q_d)",
        )
    )
    rel, tau0 = _relative_tcp_acceleration(damped, model)
    out.append(
        check(
            f"{JOINT_LAW}, dynamic N: TCP acceleration of the nullspace torque, max |J M^-1 tau_0| / "
            "max |J| |M^-1 tau_0| over the run",
            rel,
            "no TCP interference",
            rel < JOINT_NO_INTERFERENCE_REL,
            f"the nullspace torque (up to {tau0:.3g} N m) accelerates the TCP ({rel:.2g} of the bound, "
            f"above {JOINT_NO_INTERFERENCE_REL:g})",
            f"{rel:.2g} of the bound, for a torque of up to {tau0:.3g} N m: J M^-1 N = 0, so the damping adds no "
            "TCP acceleration at any instant; it changes only the joint motion, whose objective q_d it reaches",
        )
    )
    rel_s, _ = _relative_tcp_acceleration(static, model)
    s_all = _latest([x[2] for x in s])
    out.append(
        Check(
            what=f"{JOINT_LAW}, static N, D_null = {gain_text(static.gains.D_null)}: {name} overshoot (%), "
            f"{band} settling of all joints (s), relative TCP acceleration of the nullspace torque",
            ours=plain([s[lead][0], s_all, rel_s]),
            report="(the report's figures show no static-projector run)",
            verdict=NO_CLAIM,
            reason=f"our scenario shows: with the static projector {name} overshoots {s[lead][0]:.3g} % "
            f"({d[lead][0]:.2g} % with the dynamic one, {u[lead][0]:.3g} % without damping), all joints settle at "
            f"{_seconds(s_all)} ({_seconds(all_u)} without), and its torque accelerates the TCP ({rel_s:.2g} of the "
            f"bound, {'above' if rel_s > JOINT_INTERFERENCE_REL else 'not above'} "
            f"{JOINT_INTERFERENCE_REL:g}): "
            + (
                "the report's picture needs the dynamically consistent N"
                if s[lead][0] > NO_OVERSHOOT_PCT
                else f"this projector, too, keeps {name} within {NO_OVERSHOOT_PCT:g} %"
            ),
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
