"""Contact and the momentum observer (Tasks 10-12): the wall run's settled
position, contact time and penetration, the estimate against the ideal
first-order lag, and its noise and detection delay per observer gain."""

from __future__ import annotations

import numpy as np

from .. import analysis
from ..run import Run
from .check import DEPENDS_ON_GAINS, Check, check, plain
from .runs import by_suffix, gain_text, stated, uniform_text
from .tolerances import FINAL_POSITION_TOL_M

STEADY_WINDOW_S = 1.0  # ours: x_steady is the mean TCP x over the last this many seconds of a run
CONTACT_TIME_TOL_S = 0.05  # ours: the contact time agrees with the report's (Figure 3.16's run) within this
PENETRATION_BOUND_M = 2e-3  # ours: the TCP never passes the wall by more than this
SPIKE_WINDOW_S = 0.5  # ours: the contact spike is looked for within this time after first contact
SPIKE_RATIO = 3.0  # ours: a spike is |tau_hat| this many times its largest value before contact
LAG_REL_TOL = 0.05  # ours: the estimate follows the ideal lag within this fraction of its peak
CONTACT_STEADY_BAND = 0.05  # ours: the contact torque is constant once within this fraction of its final value
SETTLED_TIME_CONSTANTS = 5  # ours: the estimate has settled this many 1/K_I after that (e^-5 < 1 % left)
SETTLED_ESTIMATE_REL_TOL = 0.05  # ours: ... and then equals the true torque within this fraction
NOISE_RATIO = 5.0  # ours: Task 11's estimate is noisy when its rms is this many times Task 10's
DETECTION_FRACTION = 0.5  # ours: Tasks 11/12 detect contact when |tau_hat| reaches this fraction of it
NOISE_FREE_WALL_RUN = "task10_observer_wall"  # Task 11 compares its estimate noise with this run's
# Task 10's wall run with Task 9's other gain set: the report does not give Task 10's gains, and its
# contact time is a property of them.
ALTERNATIVE_GAINS_WALL_RUN = "task10_observer_wall_gains_8_20"
# Ours: another gain set's contact time within this fraction of the report's is "next to it" (the
# report's timeline is that of gains like those), where the headline run's is not.
CONTACT_TIME_NEAR_FRACTION = 0.1


def noise_free_wall_run(ctx, task: int) -> Run:
    run = ctx.runs.get(NOISE_FREE_WALL_RUN)
    if run is None:
        raise KeyError(f"Task {task} compares with {NOISE_FREE_WALL_RUN}, which is not in this report")
    return run


def _gains_origin(ctx, run: Run) -> str:
    """The clause naming another task's run with the same K and D (", Task N's '<response>' set"), or ""."""
    for other in ctx.runs.values():
        g = other.gains
        if (
            other.scenario.task != run.scenario.task
            and g.controller == run.gains.controller
            and g.K is not None
            and np.array_equal(g.K, run.gains.K)
            and np.array_equal(g.D, run.gains.D)
        ):
            response = stated(other).get("response", "")
            return f", Task {other.scenario.task}'s '{response.replace('_', ' ')}' set"
    return ""


def task_10(runs, ctx):
    out = []
    wall, free = by_suffix(runs, "_observer_wall"), by_suffix(runs, "_observer_no_wall")
    tw, tf = wall.trajectory, free.trajectory
    st = stated(wall)
    x_ss = float(tw.pose[tw.t >= tw.t[-1] - STEADY_WINDOW_S, 0].mean())
    out.append(
        check(
            f"x_steady with the wall (m, mean of the last {STEADY_WINDOW_S:g} s)",
            x_ss,
            st["x_steady"],
            abs(x_ss - st["x_steady"]) < FINAL_POSITION_TOL_M,
            f"x settles at {x_ss:.4f}",
        )
    )
    t_c = analysis.contact_time(tw)
    out += _contact_time(wall, [r for r in runs if r.scenario.name == ALTERNATIVE_GAINS_WALL_RUN], ctx)
    pen = float(tw.penetration.max())
    out.append(
        check(
            "largest penetration behind the wall (m)",
            pen,
            f"< {PENETRATION_BOUND_M} (our bound)",
            pen < PENETRATION_BOUND_M,
            f"penetration {pen:.3g} m exceeds the bound",
        )
    )
    before = np.abs(tw.tau_hat[tw.t < t_c]).max() if t_c else 0.0
    after = np.abs(tw.tau_hat[(tw.t >= t_c) & (tw.t < t_c + SPIKE_WINDOW_S)]).max() if t_c else 0.0
    out.append(
        check(
            f"observer |tau_hat| before contact vs within {SPIKE_WINDOW_S:g} s after it (N m)",
            [before, after],
            "spike at contact",
            after > SPIKE_RATIO * before,
            "no clear jump at contact",
        )
    )
    lag = analysis.observer_lag_error(tw, wall.gains.K_I, wall.scenario.dt)
    out.append(
        check(
            "estimate vs first-order lag 1/K_I of the true external torque: max error (N m, rel. to peak)",
            [lag["max_error_nm"], lag["relative_error"]],
            "first-order lag (Problem 2.4.5)",
            lag["relative_error"] < LAG_REL_TOL,
            "the estimate departs from the ideal lag",
        )
    )
    final = tw.tau_ext[-1]
    drift = np.linalg.norm(tw.tau_ext - final, axis=1) / np.linalg.norm(final)
    steady_from = analysis.settle_time(tw.t, drift, CONTACT_STEADY_BAND)
    settled_after = SETTLED_TIME_CONSTANTS / float(wall.gains.K_I[0, 0])
    if steady_from is not None and steady_from + settled_after <= tw.t[-1]:
        after = tw.t >= steady_from + settled_after
        rel = float(
            (
                np.linalg.norm(tw.tau_hat[after] - tw.tau_ext[after], axis=1)
                / np.linalg.norm(tw.tau_ext[after], axis=1)
            ).max()
        )
        out.append(
            check(
                f"relative estimate error {SETTLED_TIME_CONSTANTS:g}/K_I after the contact torque is "
                f"constant (from {steady_from:.2f} s)",
                rel,
                f"< {SETTLED_ESTIMATE_REL_TOL:g}",
                rel < SETTLED_ESTIMATE_REL_TOL,
                f"error {rel:.3g}",
            )
        )
    x_free = float(tf.pose[tf.t >= tf.t[-1] - STEADY_WINDOW_S, 0].mean())
    out.append(
        check(
            "x_steady without the wall (m)",
            x_free,
            stated(free)["x_steady"],
            abs(x_free - stated(free)["x_steady"]) < FINAL_POSITION_TOL_M,
            f"x settles at {x_free:.4f}",
        )
    )
    ratio = float(np.abs(tf.tau_hat).max() / np.abs(tw.tau_hat).max())
    out.append(
        check(
            "peak |tau_hat| without wall / with wall",
            ratio,
            stated(free)["ratio_to_wall_run"],
            ratio <= stated(free)["ratio_to_wall_run"],
            f"ratio {ratio:.2g}: without the wall the estimate is the joint friction -D dq "
            f"({uniform_text(free.scenario.joint_damping)} N m s/rad, not in the observer's model); "
            "it decays to zero as the arm stops",
        )
    )
    return out


def _contact_time(wall: Run, alternatives: list[Run], ctx) -> list[Check]:
    """The contact time of the headline wall run, and of the same run with another gain set: the report
    gives no gains for Task 10, so its time says which gains its run had."""
    rep = stated(wall)["contact_time"]
    task = wall.scenario.task

    def bare(r: Run) -> str:
        return f"K = {gain_text(r.gains.K)}, D = {gain_text(r.gains.D)}"

    def gains(r: Run) -> str:
        return bare(r) + _gains_origin(ctx, r)

    def at(t) -> str:
        return "never touches the wall" if t is None else f"reaches the wall at {t:.3g} s"

    t_c = analysis.contact_time(wall.trajectory)
    times = {wall.scenario.name: t_c} | {a.scenario.name: analysis.contact_time(a.trajectory) for a in alternatives}
    b = uniform_text(wall.scenario.joint_damping)
    why = (
        f"the report does not state Task {task}'s controller gains, and the contact time is a property of them "
        f"(at b = {b} N m s/rad): with ours ({gains(wall)}) the TCP {at(t_c)}"
        + "".join(f"; with {gains(a)} ({a.scenario.name}) it {at(times[a.scenario.name])}" for a in alternatives)
        + f"; the report's run at {rep:g} s"
    )
    if t_c is not None and abs(t_c - rep) < CONTACT_TIME_TOL_S:
        verdict = "matches"
    else:
        near = [
            a
            for a in alternatives
            if times[a.scenario.name] is not None
            and abs(times[a.scenario.name] - rep) <= CONTACT_TIME_NEAR_FRACTION * rep
        ]
        verdict = DEPENDS_ON_GAINS if near else "differs"
        if near:
            why += (
                f": the report's timeline is that of gains like {bare(near[0])} "
                f"({abs(times[near[0].scenario.name] - rep):.2g} s from it, within "
                f"{CONTACT_TIME_NEAR_FRACTION:.0%}; {abs(t_c - rep):.2g} s with ours); the other checks use ours"
            )
    out = [Check(what="contact time (s)", ours=plain(t_c), report=rep, verdict=verdict, reason=why)]
    for a in alternatives:
        t_a = times[a.scenario.name]
        out.append(
            Check(
                what=f"contact time (s) with {bare(a)} ({a.scenario.name})",
                ours=plain(t_a),
                report=rep,
                verdict=verdict,
                reason=f"the same run with these gains {at(t_a)}, "
                + ("" if t_a is None else f"{abs(t_a - rep):.2g} s from the report's {rep:g} s; ")
                + "see 'contact time (s)'",
            )
        )
    return out


def noise_numbers(run: Run) -> dict:
    tr = run.trajectory
    lag = analysis.observer_lag_error(tr, run.gains.K_I, run.scenario.dt)
    return {
        "K_I": float(run.gains.K_I[0, 0]),
        "estimate_noise_rms_nm": lag["noise_rms_nm"],
        "detection_delay_s": analysis.detection_delay(tr, DETECTION_FRACTION),
        "ideal_delay_s": float(np.log(1.0 / (1.0 - DETECTION_FRACTION)) / run.gains.K_I[0, 0]),
    }


def task_11(runs, ctx):
    out = []
    for r in runs:
        noisy = noise_numbers(r)
        clean = noise_free_wall_run(ctx, r.scenario.task)
        clean_rms = noise_numbers(clean)["estimate_noise_rms_nm"]
        out.append(
            check(
                f"estimate noise rms (N m): with noise vs Task {clean.scenario.task} without",
                [noisy["estimate_noise_rms_nm"], clean_rms],
                "the estimate becomes noisy",
                noisy["estimate_noise_rms_nm"] > NOISE_RATIO * clean_rms,
                "noise barely shows in the estimate",
            )
        )
    return out


def task_12(runs, ctx):
    nums = sorted((noise_numbers(r) for r in runs), key=lambda d: d["K_I"])
    rms = [d["estimate_noise_rms_nm"] for d in nums]
    delay = [d["detection_delay_s"] for d in nums]
    ok_rms = all(a < b for a, b in zip(rms, rms[1:]))
    ok_delay = None not in delay and all(a > b for a, b in zip(delay, delay[1:]))
    ideal = f"ln{1.0 / (1.0 - DETECTION_FRACTION):g}/K_I"  # the first-order lag's time to the fraction
    return [
        check(
            "per K_I (ascending): estimate noise rms (N m)",
            {d["K_I"]: d["estimate_noise_rms_nm"] for d in nums},
            "low gain smooth, high gain noisy",
            ok_rms,
            "noise rms does not grow with K_I",
        ),
        check(
            f"per K_I: detection delay to {DETECTION_FRACTION:.0%} of the contact torque (s) (ideal {ideal})",
            {d["K_I"]: [d["detection_delay_s"], d["ideal_delay_s"]] for d in nums},
            "low gain slow, high gain fast",
            ok_delay,
            "delay does not shrink with K_I",
        ),
    ]
