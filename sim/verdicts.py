"""Per task: our key numbers, the report's stated values, and a verdict.

The report's claims and stated numbers live in each scenario's `report:`
block; this module turns a task's runs into checks. A check is "matches"
when our number agrees with the report's statement within the stated
tolerance, otherwise "differs" with the reason. Acceptance bounds that are
ours (not the report's) are named constants, shared with the tests.
"""
from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass, field

import numpy as np

from . import analysis
from .run import Run, simulate

PENETRATION_BOUND_M = 2e-3          # wall: the TCP never passes the wall by more than this
HOLD_BOUND_RAD = 1e-6               # Task 4: gravity compensation keeps q at q0 within this
FINAL_ANGLE_TOL_DEG = 0.1           # Tasks 2/3: settled angles
FINAL_POSITION_TOL_M = 1e-3         # Tasks 3/8/10: settled TCP positions
TABLE_TOL = 0.01                    # Task 7: the report prints two decimals
UNDERDAMPED_OVERSHOOT_PCT = 5.0     # a response with more overshoot than this is oscillatory
NO_OVERSHOOT_PCT = 1.0              # ... and with less than this it has none
SELF_MOTION_SPEED = 0.01            # rad/s: below this the nullspace motion counts as settled
TASK16_TCP_BOUND = 1e-3             # m: issue 4's bound on the TCP paths' difference with / without damping
AVOIDANCE_M_BOUND = 0.03            # Task 17 (exact-measure variant): the exact m stays above this
REPORT_AVOIDANCE_M_FRACTION = 0.5   # Task 17: with avoidance m_kin = l1 l2 |sin q2| stays above this x threshold
DETECTION_FRACTION = 0.5            # Tasks 11/12: detected when |tau_hat| reaches half the contact torque


@dataclass
class Check:
    what: str
    ours: object
    report: object
    verdict: str
    reason: str = ""


@dataclass
class TaskSummary:
    task: int
    runs: list[dict] = field(default_factory=list)
    checks: list[Check] = field(default_factory=list)

    @property
    def verdict(self) -> str:
        return "matches" if all(c.verdict == "matches" for c in self.checks) else "differs"

    def to_json(self) -> dict:
        return {"task": self.task, "verdict": self.verdict,
                "reason": "; ".join(c.reason for c in self.checks if c.verdict != "matches"),
                "checks": [asdict(c) for c in self.checks], "runs": self.runs}


def _check(what, ours, report, ok: bool, reason_if_not: str, reason_if_ok: str = "") -> Check:
    return Check(what=what, ours=_plain(ours), report=_plain(report), verdict="matches" if ok else "differs",
                 reason=reason_if_ok if ok else reason_if_not)


def _plain(v):
    """JSON-friendly: numpy to lists/floats, rounded to 6 significant digits."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (float, np.floating)):
        return float(f"{float(v):.6g}")
    if isinstance(v, np.integer):
        return int(v)
    return v


def _wrap_deg(a):
    return (np.asarray(a) + 180.0) % 360.0 - 180.0


def _stated(run: Run) -> dict:
    return run.scenario.report.get("stated", {}) or {}


def _by_suffix(runs: list[Run], suffix: str) -> Run:
    for r in runs:
        if r.scenario.name.endswith(suffix):
            return r
    raise KeyError(f"no run named *{suffix} among {[r.scenario.name for r in runs]}")


def _noise_free_wall_run(ctx) -> Run:
    run = ctx.runs.get("task10_observer_wall")
    if run is None:
        raise KeyError("Task 11 compares with task10_observer_wall, which is not in this report")
    return run


# --- tasks -------------------------------------------------------------------

def task_2(runs, ctx):
    out = []
    for r in runs:
        q_end = np.degrees(r.trajectory.q[-1])
        want = np.array(_stated(r)["q_steady_deg"])
        err = np.abs(_wrap_deg(q_end - want)).max()
        out.append(_check("settled joint angles (deg) at t_end", q_end, want, err < FINAL_ANGLE_TOL_DEG,
                          f"settled {err:.3g} deg away from the report's value"))
    return out


def task_3(runs, ctx):
    out = []
    for r in runs:
        tr, st = r.trajectory, _stated(r)
        xy_err = np.abs(tr.pose[-1, :2] - np.array(st["x_steady"])).max()
        phi_err = abs(_wrap_deg(np.degrees(tr.pose[-1, 2]) - st["phi_steady_deg"]))
        speed = np.abs(tr.tcp_velocity[-1]).max()
        out.append(_check("settled TCP [x, y] (m) and phi (deg)", list(tr.pose[-1, :2]) + [np.degrees(tr.pose[-1, 2])],
                          st["x_steady"] + [st["phi_steady_deg"]],
                          xy_err < FINAL_POSITION_TOL_M and phi_err < FINAL_ANGLE_TOL_DEG,
                          f"TCP {xy_err:.3g} m / {phi_err:.3g} deg away from the report's value"))
        out.append(_check("TCP speed at t_end (max of |dx|, |dy|, |dphi|)", speed, st["dx_steady"], speed < 1e-3,
                          f"still moving at {speed:.3g}"))
    return out


def task_4(runs, ctx):
    out = []
    for r in runs:
        dev = np.abs(r.trajectory.q - r.scenario.q0).max()
        out.append(_check("largest |q - q0| over the run (rad)", dev, _stated(r)["q_steady_deg"], dev < HOLD_BOUND_RAD,
                          f"drifted {dev:.3g} rad from q0"))
    return out


def _classify(runs, metric, kinds):
    """Each run's response class from its step response: oscillatory when some
    coordinate swings across the target twice or more; otherwise the fastest
    settling run is the well/critically damped one and the slower ones are
    over-damped. A coupled, non-oscillating response may still overshoot in
    one joint (one crossing), so overshoot alone does not decide."""
    out = []
    metrics = {r.scenario.name: metric(r) for r in runs}
    finite = [m["settle_time_s"] for m in metrics.values() if m["settle_time_s"] is not None]
    fastest = min(finite) if finite else None
    for r in runs:
        m = metrics[r.scenario.name]
        kind = _stated(r)["response"]
        sw, ov, ts = m["crossings"], m["overshoot_pct"], m["settle_time_s"]
        if kind in kinds["oscillatory"]:
            ok, why = sw >= 2, f"{sw} crossing(s) of the target: it does not oscillate"
        elif kind in kinds["over"]:
            ok = sw <= 1 and (ts is None or (fastest is not None and ts > fastest))
            why = f"{sw} crossing(s), settles at {ts} s (fastest run of the task: {fastest} s)"
        else:
            ok = sw <= 1 and ts is not None and ts == fastest
            why = f"{sw} crossing(s), settles at {ts} s (fastest run of the task: {fastest} s)"
        out.append(_check(f"{r.scenario.name}: {kind} (crossings of the target, overshoot %, 2 % settling s)",
                          [sw, ov, ts], kind, ok, why))
    return out


def task_5(runs, ctx):
    metric = lambda r: analysis.joint_step_response(r.trajectory, r.scenario.q0, r.gains.q_d)  # noqa: E731
    return _classify(runs, metric, {"oscillatory": ("underdamped",), "over": ("overdamped",)})


def task_6(runs, ctx):
    out = []
    for r in runs:
        tr = r.trajectory
        q_ss = tr.q[-1]
        predicted = -np.linalg.solve(r.gains.K_p, ctx.model(r).gravity_torque(q_ss))
        error = q_ss - r.gains.q_d
        gap = np.abs(error - predicted).max()
        out.append(_check("steady-state error q_ss - q_d (deg) against -K_p^-1 g(q_ss)",
                          {"error_deg": np.degrees(error), "minus_Kp_inv_g_deg": np.degrees(predicted), "gap_rad": gap},
                          "a steady-state error", np.abs(error).max() > np.radians(1.0) and gap < 1e-6,
                          f"error {np.degrees(np.abs(error).max()):.3g} deg, gap to K_p^-1 g = {gap:.3g} rad"))
        compensated = ctx.runs.get("task05_pd_well_damped")
        if compensated is not None:
            rms6 = float(np.sqrt(np.mean(tr.tau ** 2)))
            rms5 = float(np.sqrt(np.mean(compensated.trajectory.tau ** 2)))
            out.append(_check("rms torque (N m), without vs with gravity compensation (Task 5 well-damped)",
                              [rms6, rms5], "torque demand increases", rms6 > rms5,
                              f"rms torque {rms6:.3g} N m is not above {rms5:.3g} N m"))
    return out


def task_7(runs, ctx):
    out = []
    for r in runs:
        st = _stated(r)
        table = np.array(st["K_d"])
        diff = np.abs(r.gains.K_d - table)
        bad = [(int(i), int(j)) for i, j in zip(*np.nonzero(diff > TABLE_TOL))]
        reasons = "; ".join(f"entry ({i + 1},{j + 1}): report {table[i, j]:.2f}, model {r.gains.K_d[i, j]:.4f}"
                            for i, j in bad)
        out.append(_check(f"zeta = {st['zeta']}: K_d table (2 decimals)", r.gains.K_d, table, not bad,
                          reasons + " (docs/errata.md erratum 1: a typo; the zeta = 0.2 and 1.8 tables scale to 3.82)"))
    metric = lambda r: analysis.joint_step_response(r.trajectory, r.scenario.q0, r.gains.q_d)  # noqa: E731
    out += _classify(runs, metric, {"oscillatory": ("underdamped",), "over": ("overdamped",)})
    return out


def task_8(runs, ctx):
    out = []
    for r in runs:
        tr, st = r.trajectory, _stated(r)
        jac = ctx.model(r).jacobian(tr.q[-1])
        det = float(np.linalg.det(jac))
        finite = bool(np.all(np.isfinite(tr.q)) and np.all(np.isfinite(tr.tau)))
        err = float(np.linalg.norm(tr.pose[-1, :2] - r.gains.x_d))
        reach = float(sum(link.length for link in r.scenario.robot.links))
        if np.linalg.norm(r.gains.x_d) < reach:
            out.append(_check(f"{r.scenario.name}: final TCP error (m)", err, 0.0, err < FINAL_POSITION_TOL_M,
                              f"TCP {err:.3g} m from x_d"))
        else:
            dist = float(np.linalg.norm(tr.pose[-1, :2]))
            out.append(_check(f"{r.scenario.name}: no NaN; TCP distance from the base at rest (m)",
                              {"finite": finite, "tcp_distance": dist, "final_m_exact": tr.manipulability[-1]},
                              "no instability", finite,
                              "the run produced non-finite values",
                              f"the arm stretches towards x_d and stops at the reach {reach:.3g} m, at the "
                              f"singularity (m = {tr.manipulability[-1]:.2g}): there J^T maps the remaining "
                              "radial spring force K (x_d - x) to zero torque, so nothing blows up; J^T-based "
                              "impedance never inverts J"))
        stated_det, printed = st["det_jacobian"], np.array(st["jacobian"])
        printed_det = float(np.linalg.det(printed))
        # Rows x, y of J hold -y and x of the TCP in column 1: the printed matrix says where its TCP was.
        printed_tcp = [float(printed[1, 0]), float(-printed[0, 0])]
        links = r.scenario.robot.links
        l1l2 = float(links[0].length * links[1].length)
        why = (f"ours {det:.4f} at q = {np.degrees(tr.q[-1]).round(1).tolist()} deg, TCP "
               f"{tr.pose[-1, :2].round(4).tolist()}; the report's printed J has det {printed_det:.4f} "
               f"(= l1 l2 sin q2, q2 = {np.degrees(np.arcsin(np.clip(printed_det / l1l2, -1, 1))):.1f} deg or its "
               f"supplement) and TCP {np.round(printed_tcp, 4).tolist()}")
        if abs(printed_det - stated_det) > 5e-4:
            why += f"; its stated det {stated_det} does not match its own matrix (docs/errata.md erratum 2)"
        if np.linalg.norm(r.gains.x_d) < reach:
            why += ": the same TCP, another point of the redundant arm's self-motion manifold"
        else:
            why += (f": {np.linalg.norm(np.subtract(printed_tcp, r.gains.x_d)):.2f} m from x_d, so the printed "
                    "state is not the arm at rest reaching for the target")
        out.append(_check(f"{r.scenario.name}: det J (3x3, rows x y phi) at rest", det, stated_det,
                          abs(det - stated_det) < 5e-4, why))
    return out


def task_9(runs, ctx):
    metric = lambda r: analysis.tcp_step_response(r.trajectory, r.gains.x_d)  # noqa: E731
    checks = _classify(runs, metric, {"oscillatory": ("oscillatory",), "over": ("overdamped",)})
    for check, r in zip(checks, runs):
        if check.verdict == "differs" and _stated(r)["response"] == "oscillatory":
            # What-if, to name the cause: the same run with a tenth of the plant's joint friction.
            light = simulate(dataclasses.replace(r.scenario, joint_damping=0.1 * r.scenario.joint_damping))
            swings = metric(light)["crossings"]
            check.reason += (f"; the plant's joint friction {r.scenario.joint_damping.tolist()} N m s/rad "
                             f"(SPEC's default; the report gives none) damps it: with a tenth of it the same "
                             f"gains cross the target {swings} times")
    return checks


def task_10(runs, ctx):
    out = []
    wall, free = _by_suffix(runs, "_observer_wall"), _by_suffix(runs, "_observer_no_wall")
    tw, tf = wall.trajectory, free.trajectory
    st = _stated(wall)
    x_ss = float(tw.pose[tw.t >= tw.t[-1] - 1.0, 0].mean())
    out.append(_check("x_steady with the wall (m, mean of the last 1 s)", x_ss, st["x_steady"],
                      abs(x_ss - st["x_steady"]) < FINAL_POSITION_TOL_M, f"x settles at {x_ss:.4f}"))
    t_c = analysis.contact_time(tw)
    sooner = t_c is not None and t_c < st["contact_time"]
    out.append(_check("contact time (s)", t_c, st["contact_time"],
                      t_c is not None and abs(t_c - st["contact_time"]) < 0.05,
                      "the report does not state Task 10's controller gains; with ours (K = "
                      f"{wall.gains.K[0, 0]:g} I, D = {wall.gains.D[0, 0]:g} I, Task 9's 'critically damped' set) "
                      f"the TCP reaches the wall {'sooner' if sooner else 'later'}"))
    pen = float(tw.penetration.max())
    out.append(_check("largest penetration behind the wall (m)", pen, f"< {PENETRATION_BOUND_M} (our bound)",
                      pen < PENETRATION_BOUND_M, f"penetration {pen:.3g} m exceeds the bound"))
    before = np.abs(tw.tau_hat[tw.t < t_c]).max() if t_c else 0.0
    after = np.abs(tw.tau_hat[(tw.t >= t_c) & (tw.t < t_c + 0.5)]).max() if t_c else 0.0
    out.append(_check("observer |tau_hat| before contact vs within 0.5 s after it (N m)", [before, after],
                      "spike at contact", after > 3.0 * before, "no clear jump at contact"))
    lag = analysis.observer_lag_error(tw, wall.gains.K_I, wall.scenario.dt)
    out.append(_check("estimate vs first-order lag 1/K_I of the true external torque: max error (N m, rel. to peak)",
                      [lag["max_error_nm"], lag["relative_error"]], "first-order lag (Problem 2.4.5)",
                      lag["relative_error"] < 0.05, "the estimate departs from the ideal lag"))
    final = tw.tau_ext[-1]
    drift = np.linalg.norm(tw.tau_ext - final, axis=1) / np.linalg.norm(final)
    steady_from = analysis.settle_time(tw.t, drift, 0.05)
    k_i = float(wall.gains.K_I[0, 0])
    if steady_from is not None and steady_from + 5 / k_i <= tw.t[-1]:
        after = tw.t >= steady_from + 5 / k_i
        rel = float((np.linalg.norm(tw.tau_hat[after] - tw.tau_ext[after], axis=1)
                     / np.linalg.norm(tw.tau_ext[after], axis=1)).max())
        out.append(_check(f"relative estimate error 5/K_I after the contact torque is constant (from "
                          f"{steady_from:.2f} s)", rel, "< 0.05", rel < 0.05, f"error {rel:.3g}"))
    x_free = float(tf.pose[tf.t >= tf.t[-1] - 1.0, 0].mean())
    out.append(_check("x_steady without the wall (m)", x_free, _stated(free)["x_steady"],
                      abs(x_free - _stated(free)["x_steady"]) < FINAL_POSITION_TOL_M, f"x settles at {x_free:.4f}"))
    ratio = float(np.abs(tf.tau_hat).max() / np.abs(tw.tau_hat).max())
    out.append(_check("peak |tau_hat| without wall / with wall", ratio, _stated(free)["ratio_to_wall_run"],
                      ratio <= _stated(free)["ratio_to_wall_run"],
                      f"ratio {ratio:.2g}: without the wall the estimate is the joint friction -D dq "
                      "(1 N m s/rad, not in the observer's model); it decays to zero as the arm stops"))
    return out


def _noise_numbers(run: Run) -> dict:
    tr = run.trajectory
    lag = analysis.observer_lag_error(tr, run.gains.K_I, run.scenario.dt)
    return {"K_I": float(run.gains.K_I[0, 0]), "estimate_noise_rms_nm": lag["noise_rms_nm"],
            "detection_delay_s": analysis.detection_delay(tr, DETECTION_FRACTION),
            "ideal_delay_s": float(np.log(1.0 / (1.0 - DETECTION_FRACTION)) / run.gains.K_I[0, 0])}


def task_11(runs, ctx):
    out = []
    for r in runs:
        noisy = _noise_numbers(r)
        clean_rms = _noise_numbers(_noise_free_wall_run(ctx))["estimate_noise_rms_nm"]
        out.append(_check("estimate noise rms (N m): with noise vs Task 10 without",
                          [noisy["estimate_noise_rms_nm"], clean_rms], "the estimate becomes noisy",
                          noisy["estimate_noise_rms_nm"] > 5 * clean_rms, "noise barely shows in the estimate"))
    return out


def task_12(runs, ctx):
    nums = sorted((_noise_numbers(r) for r in runs), key=lambda d: d["K_I"])
    rms = [d["estimate_noise_rms_nm"] for d in nums]
    delay = [d["detection_delay_s"] for d in nums]
    ok_rms = all(a < b for a, b in zip(rms, rms[1:]))
    ok_delay = None not in delay and all(a > b for a, b in zip(delay, delay[1:]))
    return [
        _check("per K_I (ascending): estimate noise rms (N m)", {d["K_I"]: d["estimate_noise_rms_nm"] for d in nums},
               "low gain smooth, high gain noisy", ok_rms, "noise rms does not grow with K_I"),
        _check(f"per K_I: detection delay to {DETECTION_FRACTION:.0%} of the contact torque (s) (ideal ln2/K_I)",
               {d["K_I"]: [d["detection_delay_s"], d["ideal_delay_s"]] for d in nums},
               "low gain slow, high gain fast", ok_delay, "delay does not shrink with K_I"),
    ]


# Task 16's pairs of runs, with and without nullspace damping: (label, with, without) name suffixes.
TASK16_PAIRS = (
    ("report's law, dynamic projector", "_with_nullspace_damping", "_without_nullspace_damping"),
    ("report's law, static projector", "_with_static_nullspace_damping", "_without_nullspace_damping"),
    ("operational-space law", "_operational_space_damped", "_operational_space_undamped"),
)


def task16_tcp_gaps(runs) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(label, t, TCP distance between the runs with and without damping) per pair present."""
    task16 = [r for r in runs if r.scenario.task == 16]
    out = []
    for label, with_, without in TASK16_PAIRS:
        try:
            a, b = _by_suffix(task16, with_), _by_suffix(task16, without)
        except KeyError:
            continue
        out.append((label, a.trajectory.t, analysis.tcp_gap(a.trajectory, b.trajectory)))
    return out


def task_16(runs, ctx):
    out = []
    base = _by_suffix(runs, "without_nullspace_damping")
    model = ctx.model(base)
    settle = {}
    for r in runs:
        speed = analysis.self_motion_speed(r.trajectory, model)
        settle[r.scenario.name] = analysis.last_time_above(r.trajectory.t, speed, SELF_MOTION_SPEED)
    for name in ("_with_nullspace_damping", "_with_static_nullspace_damping"):
        r = _by_suffix(runs, name)
        acc = float(analysis.nullspace_tcp_acceleration(r.trajectory, model).max())
        gap = analysis.tcp_gap(r.trajectory, base.trajectory)
        diff, t_diff = float(gap.max()), float(r.trajectory.t[gap.argmax()])
        out.append(_check(f"{name}: self-motion settles (|dq| in ker J < {SELF_MOTION_SPEED} rad/s) at t (s), "
                          "vs without", [settle[r.scenario.name], settle[base.scenario.name]],
                          "converges faster", settle[r.scenario.name] < settle[base.scenario.name],
                          "the nullspace motion does not settle sooner"))
        dynamic = "static" not in name
        out.append(_check(f"{name}: max |J M^-1 (tau - tau_impedance)| over every step (m/s^2)", acc,
                          "no TCP interference" if dynamic else "(static projector: interferes)",
                          acc < 1e-10 if dynamic else acc > 1e-6,
                          "the nullspace torque accelerates the TCP" if dynamic
                          else "static projector shows no interference"))
        start = float(np.linalg.norm(base.trajectory.pose[0, :2] - base.gains.x_d))
        why = (f"{diff * 1e3:.0f} mm at t = {t_diff:.2f} s, not under {TASK16_TCP_BOUND * 1e3:g} mm: "
               + ("N tau_0 adds no TCP acceleration at any instant, but it changes dq within ker J, and the "
                  "dq-dependent Coriolis/centripetal terms, the configuration-dependent task inertia and the "
                  "plant's joint friction then move the TCP "
                  f"differently during the {start:.1f} m transient (velocity coupling; the TCP difference "
                  "starts one order of t later than the joints'); docs/errata.md, erratum 12" if dynamic else
                  f"this projector also accelerates the TCP directly (up to {acc:.3g} m/s^2)"))
        out.append(_check(f"{name}: largest TCP path difference to the run without (m, at t s)", [diff, t_diff],
                          "TCP unaffected", diff < TASK16_TCP_BOUND, why))
    out += _task_16_operational_space(runs, model, settle, base)
    # "the joint angles converge smoothly to their desired values": x_d = FK(q_d)
    # fixes 2 of the 3 joints' degrees of freedom; damping stops the self-motion
    # wherever the path leaves it, and nothing pulls it to q_d.
    r = _by_suffix(runs, "_with_nullspace_damping")
    q_end = _wrap_deg(np.degrees(r.trajectory.q[-1]))
    q_d = np.degrees(r.gains.q_d)
    err = float(np.abs(_wrap_deg(q_end - q_d)).max())
    tcp_err = float(np.linalg.norm(r.trajectory.pose[-1, :2] - r.gains.x_d))
    out.append(_check("_with_nullspace_damping: joint angles at t_end (deg), vs q_d", q_end.tolist(),
                      [float(v) for v in q_d], err < FINAL_ANGLE_TOL_DEG,
                      f"{err:.0f} deg from q_d, with the TCP {tcp_err * 1e3:.2f} mm from x_d = FK(q_d) and the "
                      "self-motion at rest: a 2-D task leaves one joint DOF free, damping stops it where the "
                      "transient leaves it, nothing pulls it to q_d; docs/errata.md, erratum 13"))
    return out


def _task_16_operational_space(runs, model, settle, report_base) -> list:
    """The same start and gains under operational_space_control (an extension): the law
    that cancels the task inertia and the velocity terms, with and without D_null."""
    damped, undamped = _by_suffix(runs, "_operational_space_damped"), _by_suffix(runs, "_operational_space_undamped")
    report_damped = _by_suffix(runs, "_with_nullspace_damping")
    acc = float(analysis.nullspace_tcp_acceleration(damped.trajectory, model).max())
    gap = analysis.tcp_gap(damped.trajectory, undamped.trajectory)
    report_gap = analysis.tcp_gap(report_damped.trajectory, report_base.trajectory)
    diff, t_diff = float(gap.max()), float(damped.trajectory.t[gap.argmax()])
    dt_ms = damped.scenario.dt * 1e3
    s_d, s_u = settle[damped.scenario.name], settle[undamped.scenario.name]
    return [
        _check("operational-space law: max |J M^-1 (tau - tau_task)| over every step (m/s^2)", acc,
               "no TCP interference", acc < 1e-10, "the nullspace torque accelerates the TCP"),
        _check("operational-space law: largest TCP path difference, D_null = 5 I vs 0 (m, at t s)", [diff, t_diff],
               "TCP unaffected", diff < TASK16_TCP_BOUND,
               f"{diff * 1e3:.1f} mm at t = {t_diff:.2f} s ({report_gap.max() / diff:.0f}x less than the report's "
               f"law): the law decouples the TCP in continuous time; what is left is the torque held over each "
               f"{dt_ms:g} ms step, O(dt) (it halves with dt: tests/test_sim_nullspace.py)"),
        _check("operational-space law: self-motion settles (|dq| in ker J < "
               f"{SELF_MOTION_SPEED} rad/s) at t (s), with vs without D_null", [s_d, s_u],
               "converges faster", s_d < s_u,
               "with the TCP decoupled, the self-motion's own dynamics settle it as fast without D_null"),
    ]


def _wrapped_q2(run: Run) -> np.ndarray:
    return np.degrees(np.angle(np.exp(1j * run.trajectory.q[:, 1])))


def _changes_sign(a: np.ndarray) -> bool:
    return bool(np.any(np.sign(a) != np.sign(a[0])))


def task_17(runs, ctx):
    """The report's claim on its own law (complete_control_report, m_kin = l1 l2 |sin q2|),
    then the exact-measure variant (complete_control, m = sqrt(det(Jt Jt^T)))."""
    out = []
    without, with_ = (_by_suffix(runs, "task17_without_singularity_avoidance"),
                      _by_suffix(runs, "task17_with_singularity_avoidance"))
    threshold = with_.gains.m_threshold
    bound = REPORT_AVOIDANCE_M_FRACTION * threshold
    q2_without, q2_with = _wrapped_q2(without), _wrapped_q2(with_)
    mk_without = float(without.trajectory.manipulability_report.min())
    out.append(_check("without avoidance: min m_kin = l1 l2 |sin q2| (m^2) vs threshold 0.25 l1 l2; min |q2| (deg), "
                      "final q2 (deg), q2 changes sign", [mk_without, threshold, float(np.abs(q2_without).min()),
                                                          float(q2_without[-1]), _changes_sign(q2_without)],
                      "q2 reaches 0 (m_kin below the threshold)", mk_without < threshold,
                      "the run without avoidance never gets near q2 = 0"))
    mk_with = float(with_.trajectory.manipulability_report.min())
    t_min = float(with_.trajectory.t[with_.trajectory.manipulability_report.argmin()])
    same_side = not _changes_sign(q2_with)
    out.append(_check(f"with avoidance: min m_kin (m^2, at t s) vs our bound {REPORT_AVOIDANCE_M_FRACTION:g} x "
                      "threshold; min |q2| (deg); q2 keeps its sign", [mk_with, t_min, bound,
                      float(np.abs(q2_with).min()), same_side], "keeps away from q2 = 0",
                      mk_with >= bound and same_side,
                      f"m_kin drops to {mk_with:.3g} (bound {bound:.3g})" if mk_with < bound
                      else "q2 changes sign"))
    err = float(np.linalg.norm(with_.trajectory.pose[-1, :2] - with_.gains.x_d))
    out.append(_check("with avoidance: final TCP error (m) (the avoidance acts in the nullspace)", err, 0.0,
                      err < FINAL_POSITION_TOL_M, f"TCP {err:.3g} m from x_d"))
    peak = [float(np.abs(without.trajectory.tau).max()), float(np.abs(with_.trajectory.tau).max()),
            float(np.abs(with_.trajectory.tau_nullspace).max())]
    out.append(_check("peak |tau| (N m) without / with; with: peak |nullspace part|", peak, "-",
                      all(np.isfinite(peak)), "non-finite torque"))
    ex_without, ex_with = (_by_suffix(runs, "task17_exact_measure_without_avoidance"),
                           _by_suffix(runs, "task17_exact_measure_with_avoidance"))
    ex_threshold = ex_with.gains.m_threshold
    m_without, m_with = (float(ex_without.trajectory.manipulability.min()),
                         float(ex_with.trajectory.manipulability.min()))
    out.append(_check("exact-measure variant: min exact m without avoidance vs threshold", [m_without, ex_threshold],
                      "(ours) crosses the threshold", m_without < ex_threshold,
                      "the run without avoidance never gets near the singularity"))
    out.append(_check(f"exact-measure variant: min exact m with avoidance (bound {AVOIDANCE_M_BOUND})", m_with,
                      "(ours) keeps away from the singularity", m_with > AVOIDANCE_M_BOUND,
                      f"m drops to {m_with:.3g}"))
    return out


TASKS = {2: task_2, 3: task_3, 4: task_4, 5: task_5, 6: task_6, 7: task_7, 8: task_8, 9: task_9,
         10: task_10, 11: task_11, 12: task_12, 16: task_16, 17: task_17}


class Context:
    """What a task's verdict may look at beyond its own runs."""

    def __init__(self, runs: dict[str, Run], model_for):
        self.runs = runs
        self._model_for = model_for

    def model(self, run: Run):
        return self._model_for(run.scenario.robot)


def summarize(task: int, runs: list[Run], ctx: Context) -> TaskSummary:
    summary = TaskSummary(task=task)
    for r in runs:
        rep = r.scenario.report
        summary.runs.append({"scenario": r.scenario.name, "title": r.scenario.title,
                             "report_figure": rep.get("figure"), "claim": rep.get("claim"),
                             "stated": _plain(rep.get("stated", {})), "loop_seconds": _plain(r.wall_seconds),
                             "steps": r.scenario.n_steps, "dt": r.scenario.dt})
    fn = TASKS.get(task)
    if fn is not None:
        try:
            summary.checks = fn(runs, ctx)
        except KeyError as exc:          # a task whose comparison run was not part of this report
            summary.checks = [Check(what="task comparison", ours=None, report=None, verdict="differs",
                                    reason=f"incomplete: {exc.args[0]}")]
    return summary
