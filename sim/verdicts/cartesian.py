"""Cartesian impedance (Tasks 8, 9): reaching a reachable and an unreachable
target, det J at rest against the report's printed Jacobians, and the step
response classes of three impedance gain sets."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from ..run import simulate
from .check import UNDETERMINED, Check, check, plain
from .response import classify, tcp_metric
from .runs import gain_text, stated, uniform_text
from .tolerances import FINAL_POSITION_TOL_M

# Ours: det J agrees with the report's value (printed to 4 decimals, Figures
# 3.12/3.13) within 5 units of its last digit, which also covers the rounding of
# the printed J entries it is the determinant of.
DET_TOL = 5e-4
# Ours: Task 9's what-if, run when the "oscillatory" gains do not oscillate, to
# name the cause: the same run with this fraction of the plant's joint friction.
WHAT_IF_FRICTION_FRACTION = 0.1
# Ours: the plant frictions b (N m s/rad, every joint) Task 8's reachable run is repeated at: its rest
# posture on the target drifts along the self-motion, and b decides where that drift stops.
TASK8_FRICTION_SWEEP = (0.0, 0.5, 1.0, 1.5, 2.0)
SELF_MOTION_ANGLES = 3600  # ours: TCP orientations sampled to trace the postures with the TCP on x_d
# Ours: Task 9's gains are "critically damped" when damping ratio 1 lies within this of the range of
# their linearised TCP damping ratios (over the postures the task's runs pass).
CRITICAL_ZETA_BAND = 0.1
POSTURE_STRIDE = 10  # ours: every this-many-th row of each Task 9 run is a posture the damping ratios are taken at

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
        what = f"{r.scenario.name}: det J ({jac.shape[0]}x{jac.shape[1]}, rows x y phi) at rest"
        if np.linalg.norm(r.gains.x_d) < reach and len(links) == 3:
            out.append(_reachable_det(r, ctx, what, det, stated_det, why))
        else:
            out.append(check(what, det, stated_det, abs(det - stated_det) < DET_TOL, why))
    return out


def self_motion_dets(lengths, x_d, n: int = SELF_MOTION_ANGLES) -> np.ndarray:
    """det J = l1 l2 sin q2 over the 3-link arm's postures with the TCP at x_d: the wrist at
    x_d - l3 [cos phi, sin phi] for n orientations phi, both elbows where the wrist is reachable."""
    l1, l2, l3 = lengths
    phi = np.linspace(-np.pi, np.pi, n, endpoint=False)
    wrist = np.asarray(x_d, float)[None, :] - l3 * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    c2 = (np.sum(wrist**2, axis=1) - l1**2 - l2**2) / (2 * l1 * l2)
    s2 = np.sqrt(1.0 - c2[np.abs(c2) <= 1.0] ** 2)
    return np.concatenate([l1 * l2 * s2, -l1 * l2 * s2])


def _reachable_det(r, ctx, what, det, stated_det, why) -> Check:
    """The reachable target's det J at rest: the TCP task leaves the self-motion free, and where the arm
    rests on it (so det J) is set by an unforced drift the plant friction b decides."""
    sweep = {}
    for b in TASK8_FRICTION_SWEEP:
        run = r
        if not np.allclose(r.scenario.joint_damping, b):
            run = simulate(dataclasses.replace(r.scenario, joint_damping=np.full_like(r.scenario.joint_damping, b)))
        sweep[b] = float(np.linalg.det(ctx.model(run).jacobian(run.trajectory.q[-1])))
    lengths = [float(link.length) for link in r.scenario.robot.links]
    on_target = self_motion_dets(lengths, r.gains.x_d)
    lo, hi = float(on_target.min()), float(on_target.max())
    inside = lo - DET_TOL <= stated_det <= hi + DET_TOL
    text = (
        f"undetermined by the task: the TCP task leaves the self-motion free, so the rest posture, and det J = "
        f"l1 l2 sin q2 with it, comes from an unforced drift along the self-motion that the plant friction "
        f"decides (the report gives none; ours b = {uniform_text(r.scenario.joint_damping)} N m s/rad): det J at "
        f"t_end is {', '.join(f'{d:.4f} at b = {b:g}' for b, d in sweep.items())}; over every posture with the "
        f"TCP on x_d det J takes every value in [{lo:.4f}, {hi:.4f}], and the report's {stated_det} is "
        + ("one of them" if inside else "not among them")
        + f" ({why})"
    )
    return Check(
        what=what + f"; at t_end for b = {', '.join(f'{b:g}' for b in sweep)} N m s/rad; range on the target",
        ours=plain({"det": det, "det_at_b": {f"{b:g}": d for b, d in sweep.items()}, "on_target": [lo, hi]}),
        report=stated_det,
        verdict=UNDETERMINED if inside else "differs",
        reason=text,
    )


def tcp_damping_ratios(model, q, k, d) -> np.ndarray:
    """The translational impedance's TCP modes linearised at each posture (rows of q), without the
    plant's friction: Lambda x'' + D x' + K x = 0 with Lambda = (J M^-1 J^T)^-1; K v = w^2 Lambda v,
    v^T Lambda v = 1, damping ratio v^T D v / (2 w) (exact when D is proportional, as for c I gains)."""
    jt = np.asarray(model.jacobian(q))[:, :2, :]
    mass = np.asarray(model.mass_matrix(q))
    lam = np.linalg.inv(jt @ np.linalg.solve(mass, np.transpose(jt, (0, 2, 1))))
    out = []
    for lam_i in lam:
        w2, v = scipy.linalg.eigh(k, lam_i)
        out.append(np.einsum("ji,jk,ki->i", v, d, v) / (2 * np.sqrt(w2)))
    return np.array(out)


def _task9_damping(runs, ctx, checks) -> list:
    """Each gain set's linearised TCP damping ratios over the postures of the task's runs, against its label."""
    postures = np.concatenate([r.trajectory.q[::POSTURE_STRIDE] for r in runs])
    ranges = {}
    for r in runs:
        z = tcp_damping_ratios(ctx.model(r), postures, r.gains.K, r.gains.D)
        ranges[r.scenario.name] = (float(z.min()), float(z.max()))
    label = {r.scenario.name: f"K = {gain_text(r.gains.K)}, D = {gain_text(r.gains.D)}" for r in runs}
    settle = {r.scenario.name: c.ours[2] for r, c in zip(runs, checks)}
    out = []
    for r in runs:
        name, kind = r.scenario.name, stated(r)["response"]
        lo, hi = ranges[name]
        others = "; ".join(
            f"'{stated(o).get('response', '').replace('_', ' ')}' ({label[o.scenario.name]}): "
            f"{ranges[o.scenario.name][0]:.2g}-{ranges[o.scenario.name][1]:.2g}"
            for o in runs
            if o is not r
        )
        if kind in CARTESIAN_KINDS["oscillatory"]:
            ok = lo < 1.0
        elif kind in CARTESIAN_KINDS["over"]:
            ok = lo > 1.0
        else:
            ok = lo - CRITICAL_ZETA_BAND <= 1.0 <= hi + CRITICAL_ZETA_BAND
        why = (
            f"linearised TCP damping ratios {lo:.2g}-{hi:.2g} over the {len(postures)} postures of the task's runs "
            f"(others: {others}; without the plant's friction, which only adds damping)"
        )
        more = [
            o
            for o in runs
            if o is not r
            and stated(o)["response"] in CARTESIAN_KINDS["over"]
            and ranges[o.scenario.name][0] < lo
            and ranges[o.scenario.name][1] < hi
        ]
        if not ok and kind not in CARTESIAN_KINDS["oscillatory"] and lo > 1.0:
            why += f": over-damped in every mode, not {kind.replace('_', ' ')}"
        for o in more:
            ratio = (r.gains.D[0, 0] / np.sqrt(r.gains.K[0, 0])) / (o.gains.D[0, 0] / np.sqrt(o.gains.K[0, 0]))
            why += (
                f"; and more damped than the set the report calls over-damped ({label[o.scenario.name]}): at every "
                f"posture each mode's ratio is (D/sqrt K) / (D'/sqrt K') = {ratio:.3g} times that set's, whatever "
                f"the friction: the report mislabels the two. With {label[name]} the TCP settles "
                + (f"at {settle[name]:.3g} s" if settle[name] is not None else "not within the run")
                + f", with {label[o.scenario.name]} "
                + (
                    f"at {settle[o.scenario.name]:.3g} s"
                    if settle[o.scenario.name] is not None
                    else "not within the run"
                )
                + f": the first set is faster for its {np.sqrt(r.gains.K[0, 0] / o.gains.K[0, 0]):.3g} times higher "
                "natural frequencies sqrt(K / Lambda), not for less damping"
            )
        out.append(
            Check(
                what=f"{name}: linearised TCP damping ratios (min, max over the task's postures) for its label",
                ours=plain([lo, hi]),
                report=kind,
                verdict="matches" if ok else "differs",
                reason=why,
            )
        )
    return out


def task_9(runs, ctx):
    checks = classify(runs, tcp_metric, CARTESIAN_KINDS)
    damping = _task9_damping(runs, ctx, checks)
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
    return checks + damping
