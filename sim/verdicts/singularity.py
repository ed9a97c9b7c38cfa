"""Singularity avoidance (Task 17): the report's law on its measure m_kin =
l1 l2 |sin q2| with and without avoidance, then the exact-measure variant
(m = sqrt(det(Jt Jt^T)))."""

from __future__ import annotations

import numpy as np

from ..run import Run
from .check import check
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


def task_17(runs, ctx):
    """The report's claim on its own law (complete_control_report, m_kin = l1 l2 |sin q2|),
    then the exact-measure variant (complete_control, m = sqrt(det(Jt Jt^T)))."""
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
        check(
            f"without avoidance: min m_kin = l1 l2 |sin q2| (m^2) vs threshold {threshold_l1l2:g} l1 l2; "
            "min |q2| (deg), final q2 (deg), q2 changes sign",
            [mk_without, threshold, float(np.abs(q2_without).min()), float(q2_without[-1]), _changes_sign(q2_without)],
            "q2 reaches 0 (m_kin below the threshold)",
            mk_without < threshold,
            "the run without avoidance never gets near q2 = 0",
        )
    )
    mk_with = float(with_.trajectory.manipulability_report.min())
    t_min = float(with_.trajectory.t[with_.trajectory.manipulability_report.argmin()])
    same_side = not _changes_sign(q2_with)
    out.append(
        check(
            f"with avoidance: min m_kin (m^2, at t s) vs our bound {REPORT_AVOIDANCE_M_FRACTION:g} x "
            "threshold; min |q2| (deg); q2 keeps its sign",
            [mk_with, t_min, bound, float(np.abs(q2_with).min()), same_side],
            "keeps away from q2 = 0",
            mk_with >= bound and same_side,
            f"m_kin drops to {mk_with:.3g} (bound {bound:.3g})" if mk_with < bound else "q2 changes sign",
        )
    )
    err = float(np.linalg.norm(with_.trajectory.pose[-1, :2] - with_.gains.x_d))
    out.append(
        check(
            "with avoidance: final TCP error (m) (the avoidance acts in the nullspace)",
            err,
            0.0,
            err < FINAL_POSITION_TOL_M,
            f"TCP {err:.3g} m from x_d",
        )
    )
    peak = [
        float(np.abs(without.trajectory.tau).max()),
        float(np.abs(with_.trajectory.tau).max()),
        float(np.abs(with_.trajectory.tau_nullspace).max()),
    ]
    out.append(
        check(
            "peak |tau| (N m) without / with; with: peak |nullspace part|",
            peak,
            "-",
            all(np.isfinite(peak)),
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
        check(
            "exact-measure variant: min exact m without avoidance vs threshold",
            [m_without, ex_threshold],
            "(ours) crosses the threshold",
            m_without < ex_threshold,
            "the run without avoidance never gets near the singularity",
        )
    )
    out.append(
        check(
            f"exact-measure variant: min exact m with avoidance (bound {AVOIDANCE_M_BOUND})",
            m_with,
            "(ours) keeps away from the singularity",
            m_with > AVOIDANCE_M_BOUND,
            f"m drops to {m_with:.3g}",
        )
    )
    return out
