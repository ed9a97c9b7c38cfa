"""Singularity avoidance (Task 17): the report's law on its measure m_kin =
l1 l2 |sin q2| with and without avoidance, then the exact-measure variant
(m = sqrt(det(Jt Jt^T)))."""

from __future__ import annotations

import numpy as np

from ..run import Run
from .check import FAILS_OUR_BOUND, NO_CLAIM, Check, plain
from .runs import by_suffix
from .tolerances import FINAL_POSITION_TOL_M

# Ours: with avoidance, m_kin stays above this fraction of the report's threshold
# (0.25 l1 l2, Problem 2.5.5); the scenario's k_s is the weakest decade that does.
REPORT_AVOIDANCE_M_FRACTION = 0.5
AVOIDANCE_M_BOUND = 0.03  # ours: m^2; with avoidance the exact measure m stays above this


def _wrapped_q2(run: Run) -> np.ndarray:
    return np.degrees(np.angle(np.exp(1j * run.trajectory.q[:, 1])))


def _changes_sign(a: np.ndarray) -> bool:
    return bool(np.any(np.sign(a) != np.sign(a[0])))


NO_RESULTS = "no claim in the report (Task 17 gives the function's code, no simulation or result)"


def _ours(what, value, ok: bool, shows: str, fails: str) -> Check:
    """A check of our own scenario where the report states nothing: "no claim in the report" with what our
    run shows, or "fails our bound" when our run misses the bound we set for it."""
    return Check(
        what=what,
        ours=plain(value),
        report=NO_RESULTS,
        verdict=NO_CLAIM if ok else FAILS_OUR_BOUND,
        reason=f"our scenario shows: {shows if ok else fails}",
    )


def task_17(runs, ctx):
    """The report gives Task 17's code and no results: each check states what our scenarios show, on the
    report's law (complete_control_report, m_kin = l1 l2 |sin q2|), then on the exact-measure variant
    (complete_control, m = sqrt(det(Jt Jt^T)))."""
    out = []
    without, with_ = (
        by_suffix(runs, "task17_without_singularity_avoidance"),
        by_suffix(runs, "task17_with_singularity_avoidance"),
    )
    threshold = with_.gains.m_threshold
    links = with_.scenario.robot.links
    threshold_l1l2 = float(threshold) / float(links[0].length * links[1].length)
    bound = REPORT_AVOIDANCE_M_FRACTION * threshold
    q2_without, q2_with = _wrapped_q2(without), _wrapped_q2(with_)
    mk_without = float(without.trajectory.manipulability_report.min())
    out.append(
        _ours(
            f"without avoidance: min m_kin = l1 l2 |sin q2| (m^2) vs threshold {threshold_l1l2:g} l1 l2; "
            "min |q2| (deg), final q2 (deg), q2 changes sign",
            [mk_without, threshold, float(np.abs(q2_without).min()), float(q2_without[-1]), _changes_sign(q2_without)],
            mk_without < threshold,
            f"without avoidance m_kin falls to {mk_without:.3g} m^2, below the threshold {threshold:.4g} m^2 "
            f"(|q2| down to {np.abs(q2_without).min():.2g} deg; q2 ends at {q2_without[-1]:.3g} deg"
            + (", on the other side of 0)" if _changes_sign(q2_without) else ")"),
            "the run without avoidance never gets near q2 = 0",
        )
    )
    mk_with = float(with_.trajectory.manipulability_report.min())
    t_min = float(with_.trajectory.t[with_.trajectory.manipulability_report.argmin()])
    same_side = not _changes_sign(q2_with)
    out.append(
        _ours(
            f"with avoidance: min m_kin (m^2, at t s) vs our bound {REPORT_AVOIDANCE_M_FRACTION:g} x "
            "threshold; min |q2| (deg); q2 keeps its sign",
            [mk_with, t_min, bound, float(np.abs(q2_with).min()), same_side],
            mk_with >= bound and same_side,
            f"with avoidance (k_s = {with_.gains.k_s:g}) m_kin stays at or above {mk_with:.3g} m^2 (at t = "
            f"{t_min:.3g} s; our bound {bound:.3g}), |q2| >= {np.abs(q2_with).min():.3g} deg, q2 keeps its sign",
            f"m_kin drops to {mk_with:.3g} (bound {bound:.3g})" if mk_with < bound else "q2 changes sign",
        )
    )
    err = float(np.linalg.norm(with_.trajectory.pose[-1, :2] - with_.gains.x_d))
    out.append(
        _ours(
            "with avoidance: final TCP error (m) (the avoidance acts in the nullspace)",
            err,
            err < FINAL_POSITION_TOL_M,
            f"the TCP still ends {err:.2g} m from x_d (our tolerance {FINAL_POSITION_TOL_M:g} m)",
            f"TCP {err:.3g} m from x_d",
        )
    )
    peak = [
        float(np.abs(without.trajectory.tau).max()),
        float(np.abs(with_.trajectory.tau).max()),
        float(np.abs(with_.trajectory.tau_nullspace).max()),
    ]
    out.append(
        _ours(
            "peak |tau| (N m) without / with; with: peak |nullspace part|",
            peak,
            all(np.isfinite(peak)),
            f"finite torques: peak {peak[0]:.3g} N m without, {peak[1]:.3g} N m with avoidance, of which the "
            f"nullspace part {peak[2]:.3g} N m",
            "non-finite torque",
        )
    )
    ex_without, ex_with = (
        by_suffix(runs, "task17_exact_measure_without_avoidance"),
        by_suffix(runs, "task17_exact_measure_with_avoidance"),
    )
    ex_threshold = ex_with.gains.m_threshold
    m_without, m_with = (
        float(ex_without.trajectory.manipulability.min()),
        float(ex_with.trajectory.manipulability.min()),
    )
    out.append(
        _ours(
            "exact-measure variant: min exact m without avoidance vs threshold",
            [m_without, ex_threshold],
            m_without < ex_threshold,
            f"on the exact measure, without avoidance m falls to {m_without:.3g} m^2, below the threshold "
            f"{ex_threshold:.3g} m^2",
            "the run without avoidance never gets near the singularity",
        )
    )
    out.append(
        _ours(
            f"exact-measure variant: min exact m with avoidance (bound {AVOIDANCE_M_BOUND})",
            m_with,
            m_with > AVOIDANCE_M_BOUND,
            f"with avoidance the exact m stays above {m_with:.3g} m^2 (our bound {AVOIDANCE_M_BOUND:g})",
            f"m drops to {m_with:.3g}",
        )
    )
    return out
