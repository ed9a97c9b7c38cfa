"""Joint-space regulation (Tasks 4-7): gravity compensation holds, PD step
responses, the steady-state error without gravity compensation, and the
square-root damping design's K_d tables."""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from ..run import simulate
from .check import DEPENDS_ON_GAINS, Check, check, plain
from .response import NO_OVERSHOOT_PCT, classify, joint_metric
from .runs import gain_text, stated

HOLD_BOUND_RAD = 1e-6  # ours: Task 4's gravity compensation keeps q at q0 within this (rounding level)
STEADY_STATE_ERROR_MIN_DEG = 1.0  # ours: Task 6's settled |q - q_d| counts as "a steady-state error" above this
GRAVITY_OFFSET_TOL_RAD = 1e-6  # ours: Task 6's settled error equals -K_p^-1 g(q_ss) within this
TABLE_DECIMALS = 2  # the report prints Task 7's K_d tables with two decimals (Figures 3.8-3.10)
# A printed entry agrees with the model within one unit of its last digit: the
# report's zeta = 1.8 table has entries off by one unit (docs/errata.md erratum 1).
TABLE_TOL = 10.0**-TABLE_DECIMALS
WELL_DAMPED_RUN = "task05_pd_well_damped"  # Task 6's torque is compared with this gravity-compensated run
UNCOMPENSATED_LAW = "joint_pd_uncompensated"  # Task 6's law: Task 5's joint PD without + g(q)
GRAVITY_GRID_STEP_DEG = 10.0  # ours: postures searched for the largest gravity destiffening (every joint)
GRAVITY_FD_STEP = 1e-6  # rad: central-difference step of dg/dq (error ~1e-9 N m/rad)
LINEAR_STEP_S = 0.002  # ours: time step of Task 7's linearised response (exact: the matrix exponential)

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
    out = classify(runs, joint_metric, JOINT_KINDS)
    over = [r for r in runs if stated(r)["response"] in JOINT_KINDS["over"]]
    under = [r for r in runs if stated(r)["response"] in JOINT_KINDS["oscillatory"]]
    for o in over:
        peak = {r.scenario.name: float(np.abs(r.trajectory.tau).max()) for r in runs}
        others = "; ".join(
            f"{stated(r)['response'].replace('_', ' ')} (K_p = {gain_text(r.gains.K_p)}, K_d = "
            f"{gain_text(r.gains.K_d)}) {peak[r.scenario.name]:.4g} N m"
            for r in runs
            if r is not o
        )
        lower = all(peak[o.scenario.name] < peak[u.scenario.name] for u in under) and bool(under)
        out.append(
            check(
                f"{o.scenario.name}: peak |tau| (N m) against the under-damped run's (the report's 'lower torque spikes')",
                {r.scenario.name: peak[r.scenario.name] for r in runs},
                "torque spikes at the start, lower in magnitude",
                lower,
                f"peak {peak[o.scenario.name]:.4g} N m is not below the under-damped run's ({others})",
                f"peak {peak[o.scenario.name]:.4g} N m at t = {_peak_time(o):.3g} s, against {others}",
            )
        )
    return out


def _peak_time(run) -> float:
    tr = run.trajectory
    return float(tr.t[np.abs(tr.tau).max(axis=1).argmax()])


def _torque_numbers(tr, t_end: float) -> dict:
    """rms (all joints, over rows with t <= t_end) and peak |tau| of a run's commanded torque, with its time."""
    w = tr.t <= t_end + 0.5 * (tr.t[1] - tr.t[0])
    tau = tr.tau[w]
    k = int(np.abs(tau).max(axis=1).argmax())
    return {"rms": float(np.sqrt(np.mean(tau**2))), "peak": float(np.abs(tau).max()), "t_peak": float(tr.t[w][k])}


def _uncompensated_twin(run):
    """The run's scenario with its joint PD's gravity compensation removed (same gains, start, target, window)."""
    sc = run.scenario
    return simulate(dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, type=UNCOMPENSATED_LAW)))


def gravity_stiffness(model, q: np.ndarray) -> np.ndarray:
    """dg/dq (N m/rad) per row of q, by central differences of the generated g(q) (symmetrised: g = dV/dq)."""
    q = np.atleast_2d(np.asarray(q, float))
    n = q.shape[1]
    out = np.empty((q.shape[0], n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = GRAVITY_FD_STEP
        out[:, :, j] = (np.asarray(model.gravity_torque(q + e)) - np.asarray(model.gravity_torque(q - e))) / (
            2 * GRAVITY_FD_STEP
        )
    return 0.5 * (out + np.transpose(out, (0, 2, 1)))


def largest_gravity_destiffening(model, n: int) -> tuple[float, np.ndarray]:
    """max over a GRAVITY_GRID_STEP_DEG grid of postures of -lambda_min(dg/dq): the joint stiffness k for
    which K_p = k I without + g(q) stops being positive definite somewhere; and that posture (rad)."""
    axis = np.radians(np.arange(-180.0, 180.0, GRAVITY_GRID_STEP_DEG))
    grid = np.stack(np.meshgrid(*([axis] * n), indexing="ij"), axis=-1).reshape(-1, n)
    lam = np.linalg.eigvalsh(gravity_stiffness(model, grid))[:, 0]
    i = int(lam.argmin())
    return float(-lam[i]), grid[i]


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
            out += _torque_demand(r, compensated, ctx)
    return out


def _torque_demand(r, compensated, ctx) -> list:
    """Task 6's torque against Task 5's over Task 5's window, rms and peak apart; the headline pair (the
    report's Task 6 reruns the well-damped gains) and every Task 5 gain set without + g(q)."""
    window = float(compensated.trajectory.t[-1])
    task5 = [o for o in ctx.runs.values() if o.scenario.task == compensated.scenario.task]
    pairs = [(r.trajectory, compensated)] + [
        (_uncompensated_twin(o).trajectory, o) for o in task5 if o.scenario.name != compensated.scenario.name
    ]
    rows = {}
    for tr, comp in pairs:
        label = f"K_p = {gain_text(comp.gains.K_p)}, K_d = {gain_text(comp.gains.K_d)}"
        rows[label] = (_torque_numbers(tr, window), _torque_numbers(comp.trajectory, window))
    head = next(iter(rows))
    (w6, w5) = rows[head]

    def listing(key: str, unit_fmt: str) -> str:
        return "; ".join(f"{label}: {a[key]:{unit_fmt}} vs {b[key]:{unit_fmt}} N m" for label, (a, b) in rows.items())

    rms_lower = all(a["rms"] < b["rms"] for a, b in rows.values())
    rms_higher = all(a["rms"] > b["rms"] for a, b in rows.values())
    peak_higher = all(a["peak"] > b["peak"] for a, b in rows.values())
    task = compensated.scenario.task
    what = f"over Task {task}'s {window:g} s window, without vs with gravity compensation (Task {task} gain sets)"
    rest6, rest5 = np.linalg.norm(r.trajectory.tau[-1]), np.linalg.norm(compensated.trajectory.tau[-1])
    rms_why = (
        f"the rms torque is {'lower' if rms_lower else 'higher' if rms_higher else 'not higher in every set'} "
        "without gravity compensation "
        f"({listing('rms', '.3g')}; our Task 6 run over its whole {r.trajectory.t[-1]:g} s: "
        f"{_torque_numbers(r.trajectory, r.trajectory.t[-1])['rms']:.3g} N m)"
        + (
            f": without + g(q) the arm sags to q_ss, a posture that takes less holding torque (|tau| at rest "
            f"{rest6:.3g} N m vs {rest5:.3g} N m at q_d in the headline pair), and the window is mostly rest"
            if rms_lower and rest6 < rest5
            else ""
        )
        + "; read as the average effort, 'increases torque demands' "
        + ("holds" if rms_higher else "does not hold")
    )
    peak_why = (
        f"the peak |tau| is {'higher' if peak_higher else 'not higher in every set'} without gravity "
        f"compensation ({listing('peak', '.4g')}; headline pair at t = {w6['t_peak']:.3g} / {w5['t_peak']:.3g} s): "
        "read as the largest torque the motors must give, 'increases torque demands' "
        + ("holds" if peak_higher else "does not hold for every gain set")
    )
    return [
        check(
            f"rms torque (N m) {what}",
            {label: [a["rms"], b["rms"]] for label, (a, b) in rows.items()},
            "torque demand increases",
            rms_higher,
            rms_why,
            rms_why,
        ),
        check(
            f"peak |tau| (N m) {what}",
            {label: [a["peak"], b["peak"]] for label, (a, b) in rows.items()},
            "torque demand increases",
            peak_higher,
            peak_why,
            peak_why,
        ),
    ] + [_instability(r, [(tr, comp.gains.K_p if tr is not r.trajectory else r.gains.K_p) for tr, comp in pairs], ctx)]


def _instability(r, uncompensated, ctx):
    """The report's 'possible instability' without gravity compensation: the rest state q_ss of
    M q'' + (K_d + B) q' + K_p (q - q_d) + g(q) = 0 is stable iff K_p + dg/dq(q_ss) is positive definite."""
    model = ctx.model(r)
    k_crit, q_worst = largest_gravity_destiffening(model, r.trajectory.q.shape[1])
    gains = sorted({float(np.linalg.eigvalsh(k_p)[0]) for _, k_p in uncompensated})
    margins, finite = [], True
    for tr, k_p in uncompensated:
        margins.append(float(np.linalg.eigvalsh(k_p + gravity_stiffness(model, tr.q[-1])[0])[0]))
        finite = finite and bool(np.all(np.isfinite(tr.q)))
    below = [k for k in gains if k < k_crit]
    absolute = np.angle(np.exp(1j * np.cumsum(q_worst)))  # each link's angle from +x
    upright = ", every link pointing up" if np.allclose(absolute, np.pi / 2) else ""
    why = (
        f"the uncompensated rest state q_ss is unstable where K_p + dg/dq(q_ss) is not positive definite; this "
        f"arm's gravity lowers the joint stiffness by at most {k_crit:.3g} N m/rad (at q = "
        f"{np.degrees(q_worst).round(0).tolist()} deg{upright}), so K_p = k I with k > {k_crit:.3g} is "
        f"stable at every posture: of the report's K_p ({', '.join(f'{k:g} I' for k in gains)}), "
        + (
            f"{', '.join(f'{k:g} I' for k in below)} could be unstable holding a target near that posture"
            if below
            else "none can be unstable at any target"
        )
        + f"; from the report's q0 to its q_d every run here rests stably (smallest eigenvalue of K_p + dg/dq "
        f"at its end: {', '.join(f'{m:.3g}' for m in margins)} N m/rad) and "
        + ("stays finite" if finite else "goes non-finite")
    )
    return Check(
        what="possible instability without gravity compensation: the largest gravity destiffening max_q "
        "-lambda_min(dg/dq) (N m/rad) against the report's K_p; each run's stability margin at rest",
        ours=plain({"largest_destiffening": k_crit, "at_q_deg": np.degrees(q_worst), "rest_margins": margins}),
        report="possible instability",
        verdict=DEPENDS_ON_GAINS if finite and min(margins) > 0 else "differs",
        reason=why if finite and min(margins) > 0 else why + ": a run here is unstable",
    )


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
    out += [_joint_overshoot(r, ctx) for r in runs]
    return out


def joint_overshoots(q: np.ndarray, q0: np.ndarray, q_d: np.ndarray) -> np.ndarray:
    """Each joint's overshoot past q_d (% of its step q_d - q0; 0 for a joint without a step)."""
    step = q_d - q0
    beyond = (q - q_d) * np.sign(step)
    with np.errstate(invalid="ignore", divide="ignore"):
        pct = 100.0 * np.maximum(0.0, beyond.max(axis=0)) / np.abs(step)
    return np.where(np.abs(step) > 0, pct, 0.0)


def linearised_response(mass, k_p, damping, delta0, duration: float) -> np.ndarray:
    """q - q_d of M d'' + C d' + K_p d = 0 from d(0) = delta0 at rest, every LINEAR_STEP_S (matrix exponential)."""
    n = mass.shape[0]
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(mass, k_p), -np.linalg.solve(mass, damping)]])
    step = scipy.linalg.expm(a * LINEAR_STEP_S)
    x = np.concatenate([delta0, np.zeros(n)])
    out = [x[:n]]
    for _ in range(int(round(duration / LINEAR_STEP_S))):
        x = step @ x
        out.append(x[:n])
    return np.array(out)


def modes(mass, k_p, k_d, delta0):
    """The undamped modes of M d'' + K_d d' + K_p d = 0 (K_p v = w^2 M v, v^T M v = 1): each mode's w
    (rad/s), its damping ratio v^T K_d v / (2 w) (exact for the square-root design: docs/errata.md
    erratum 7), and each joint's part of the initial error delta0 along it (rad, columns = modes)."""
    w2, v = scipy.linalg.eigh(k_p, mass)
    w = np.sqrt(w2)
    zeta = np.einsum("ji,jk,ki->i", v, k_d, v) / (2 * w)
    parts = v * (v.T @ mass @ delta0)[None, :]
    return w, zeta, parts


def _joint_overshoot(r, ctx):
    """Each joint's overshoot; for a response the report calls critically or over-damped, why the
    coupled design overshoots in one joint although each of its modes is (critically/over-)damped."""
    sc, tr, g = r.scenario, r.trajectory, r.gains
    kind = stated(r)["response"]
    ours = joint_overshoots(tr.q, sc.q0, g.q_d)
    mass = np.asarray(ctx.model(r).mass_matrix(g.q_d))
    b = np.diag(sc.joint_damping)
    delta0 = sc.q0 - g.q_d
    duration = float(tr.t[-1])
    lin = joint_overshoots(linearised_response(mass, g.K_p, g.K_d + b, delta0, duration) + g.q_d, sc.q0, g.q_d)
    lin0 = joint_overshoots(linearised_response(mass, g.K_p, g.K_d, delta0, duration) + g.q_d, sc.q0, g.q_d)
    w, zeta, parts = modes(mass, g.K_p, g.K_d, delta0)
    j = int(ours.argmax())
    worst = f"joint {j + 1} overshoots by {ours[j]:.3g} % of its step"
    rate = w * np.where(zeta < 1.0, zeta, zeta - np.sqrt(np.maximum(zeta**2 - 1.0, 0.0)))  # slowest decay per mode
    order = np.argsort(rate)  # slowest-decaying mode first
    slow = int(order[0])
    beyond = np.sign(parts[j, slow]) == -np.sign(delta0[j])  # the slowest mode's part lies past the target
    why = (
        f"{worst} (per joint {np.round(ours, 1).tolist()} %); the closed loop linearised at q_d (M(q_d), K_p, "
        f"K_d + B) overshoots joint {j + 1} by {lin[j]:.3g} % ({lin0[j]:.3g} % without the plant's friction B, "
        f"where the modes' damping ratios are {np.round(zeta[order], 3).tolist()}; the design's zeta = "
        f"{stated(r)['zeta']:g} at M(q0))"
    )
    if kind not in JOINT_KINDS["oscillatory"]:
        why += (
            f": joint {j + 1} is a sum of modes that decay at different rates (slowest rate of each: "
            f"{np.round(rate[order], 3).tolist()} 1/s), and its initial error splits into their parts "
            f"{np.round(np.degrees(parts[j, order]), 1).tolist()} deg"
        )
        if beyond:
            why += (
                "; the faster parts die out first and the slowest one, of the other sign, carries the joint past "
                "its target. Each mode is damped as designed; a joint, a mix of modes, is not, so coupled joints "
                f"overshoot under a design the report calls {kind.replace('_', ' ')}"
            )
    ok = kind in JOINT_KINDS["oscillatory"] or ours.max() <= NO_OVERSHOOT_PCT
    return Check(
        what=f"{sc.name}: overshoot per joint (% of its step), ours and linearised at q_d (with, without B)",
        ours=plain({"run": ours, "linearised": lin, "linearised_without_friction": lin0}),
        report=kind if kind in JOINT_KINDS["oscillatory"] else f"{kind}: no overshoot",
        verdict="matches" if ok else "differs",
        reason=why,
    )
