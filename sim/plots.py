"""Figures of a run (matplotlib, Agg): one column of panels, shared time axis.

Panels: joint angles, torques, TCP pose, TCP velocity, TCP path in the plane
(with the wall), observer estimate against the true external torque, and
manipulability against its threshold. A scenario may list its panels;
otherwise they follow from what the run contains.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .files import atomic_path  # noqa: E402
from .gains import ResolvedGains  # noqa: E402
from .scenario import CARTESIAN_CONTROLLERS, Scenario  # noqa: E402
from .trajectory import Trajectory  # noqa: E402

PANEL_HEIGHT = 2.3
WIDTH = 7.5
DPI = 90


def default_panels(scenario: Scenario) -> tuple[str, ...]:
    if scenario.figures:
        return scenario.figures
    panels = ["joints", "torques"]
    if scenario.controller.type in CARTESIAN_CONTROLLERS or scenario.wall is not None:
        panels += ["tcp_pose", "tcp_path"]
    if scenario.observer_gain is not None:
        panels.append("observer")
    if scenario.controller.k_s > 0:
        panels.append("manipulability")
    return tuple(panels)


def _joints(ax, tr, sc, gains):
    for i in range(tr.dof):
        (line,) = ax.plot(tr.t, np.degrees(tr.q[:, i]), label=f"q{i + 1}")
        if gains.q_d is not None:  # joint target; for a Cartesian law the q_d behind x_d = FK(q_d)
            ax.axhline(np.degrees(gains.q_d[i]), color=line.get_color(), ls="--", lw=0.8)
    ax.set_ylabel("joint angle (deg)")


def _torques(ax, tr, sc, gains):
    for i in range(tr.dof):
        ax.plot(tr.t, tr.tau[:, i], label=f"tau{i + 1}")
    ax.set_ylabel("torque (N m)")


def _tcp_pose(ax, tr, sc, gains):
    if tr.spatial:
        for i, name in enumerate(("x", "y", "z")):
            (line,) = ax.plot(tr.t, tr.pose[:, i], label=name)
            if gains.x_d is not None:
                ax.axhline(gains.x_d[i], color=line.get_color(), ls="--", lw=0.8)
        ax.set_ylabel("TCP position (m)")
        if gains.R_d is not None:  # the rotation angle between R and R_d
            cos = (np.einsum("kij,ij->k", tr.rotation, gains.R_d) - 1.0) / 2.0
            twin = ax.twinx()
            twin.plot(tr.t, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))), color="0.5", lw=0.9, label="angle to R_d")
            twin.set_ylabel("angle to R_d (deg)", color="0.4")
        return
    for i, name in enumerate(("x", "y")):
        (line,) = ax.plot(tr.t, tr.pose[:, i], label=name)
        if gains.x_d is not None:
            ax.axhline(gains.x_d[i], color=line.get_color(), ls="--", lw=0.8)
    ax.set_ylabel("TCP position (m)")
    twin = ax.twinx()
    twin.plot(tr.t, np.degrees(tr.pose[:, 2]), color="0.5", lw=0.9, label="phi")
    twin.set_ylabel("phi (deg)", color="0.4")


def _tcp_velocity(ax, tr, sc, gains):
    names = ("dx (m/s)", "dy (m/s)", "dphi (rad/s)")
    if tr.spatial:
        names = ("dx (m/s)", "dy (m/s)", "dz (m/s)", "wx (rad/s)", "wy (rad/s)", "wz (rad/s)")
    for i, name in enumerate(names):
        ax.plot(tr.t, tr.tcp_velocity[:, i], label=name)
    ax.set_ylabel("TCP velocity")


def _observer(ax, tr, sc, gains):
    for i in range(tr.dof):
        (line,) = ax.plot(tr.t, tr.tau_hat[:, i], label=f"estimate {i + 1}")
        ax.plot(tr.t, tr.tau_ext[:, i], color=line.get_color(), ls="--", lw=0.8, label=f"true {i + 1}")
    hit = np.nonzero(tr.penetration > 0)[0]
    if hit.size:
        ax.axvline(tr.t[hit[0]], color="k", ls=":", lw=1.0, label=f"contact {tr.t[hit[0]]:.3f} s")
    # The impact spike of the true torque (a few ms) would flatten everything else: clip it.
    lo = min(tr.tau_hat.min(), np.percentile(tr.tau_ext, 0.5))
    hi = max(tr.tau_hat.max(), np.percentile(tr.tau_ext, 99.5))
    pad = 0.15 * max(hi - lo, 1e-3)
    ax.set_ylim(lo - pad, hi + pad)
    peak = np.abs(tr.tau_ext).max()
    if peak > max(abs(lo), abs(hi)) + pad:
        ax.text(0.01, 0.03, f"true torque peaks at {peak:.3g} N m (clipped)", transform=ax.transAxes, fontsize=7)
    ax.set_ylabel("external torque (N m)")


def _manipulability(ax, tr, sc, gains):
    ax.plot(tr.t, tr.manipulability, label="m exact sqrt(det(J J^T))")
    ax.plot(tr.t, tr.manipulability_report, label="m report l1 l2 |sin q2|", lw=0.9)
    if gains.m_threshold > 0:
        ax.axhline(gains.m_threshold, color="r", ls="--", lw=0.9, label="threshold")
    ax.set_ylabel("manipulability")


TIME_PANELS = {
    "joints": _joints,
    "torques": _torques,
    "tcp_pose": _tcp_pose,
    "tcp_velocity": _tcp_velocity,
    "observer": _observer,
    "manipulability": _manipulability,
}


def _tcp_path(ax, tr, sc, gains):
    ax.plot(tr.pose[:, 0], tr.pose[:, 1], lw=1.2, label="TCP path")
    ax.plot(tr.pose[0, 0], tr.pose[0, 1], "o", color="g", label="start")
    ax.plot(tr.pose[-1, 0], tr.pose[-1, 1], "s", color="k", label="end")
    if gains.x_d is not None:
        ax.plot(*gains.x_d[:2], "x", color="r", ms=9, label="x_d")
    if tr.spatial:  # its projection on the base's x-y plane, no reach circle
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        return
    reach = float(sum(link.length for link in sc.robot.links))
    ax.add_patch(plt.Circle((0, 0), reach, fill=False, ls=":", color="0.6", label="reach"))
    if sc.wall is not None:
        w = sc.wall
        tangent = np.array([-w.normal[1], w.normal[0]])
        ends = np.array([w.point - 2 * tangent, w.point + 2 * tangent])
        ax.plot(ends[:, 0], ends[:, 1], color="saddlebrown", lw=2.5, label="wall")
        behind = np.array([ends[0], ends[1], ends[1] - 0.05 * w.normal, ends[0] - 0.05 * w.normal])
        ax.fill(behind[:, 0], behind[:, 1], color="saddlebrown", alpha=0.3)
    ax.set_aspect("equal", adjustable="box")
    span = 1.1 * max(reach, float(np.abs(gains.x_d).max()) if gains.x_d is not None else 0.0)
    ax.set_xlim(-span, span)
    ax.set_ylim(-span, span)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def figure(scenario: Scenario, gains: ResolvedGains, tr: Trajectory):
    panels = default_panels(scenario)
    heights = [2.0 if p == "tcp_path" else 1.0 for p in panels]
    fig, axes = plt.subplots(
        len(panels),
        1,
        figsize=(WIDTH, PANEL_HEIGHT * sum(heights) + 0.6),
        gridspec_kw={"height_ratios": heights},
        squeeze=False,
    )
    time_axes = []
    for ax, panel in zip(axes[:, 0], panels):
        if panel == "tcp_path":
            _tcp_path(ax, tr, scenario, gains)
        else:
            TIME_PANELS[panel](ax, tr, scenario, gains)
            time_axes.append(ax)
        ax.grid(True, lw=0.3)
        if panel == "tcp_path":
            ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
        else:
            ax.legend(fontsize=7, loc="upper right", ncol=2)
    for ax in time_axes:
        ax.set_xlim(tr.t[0], tr.t[-1])
    if time_axes:
        time_axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{scenario.name}: {scenario.title}" if scenario.title else scenario.name, fontsize=10)
    # Fixed margins: tight_layout costs a full extra draw per figure.
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.11, right=0.89, top=1 - 0.45 / height, bottom=0.45 / height, hspace=0.35)
    return fig


def save_tcp_gap_figure(series, path: Path, bound: float) -> None:
    """Task 16: the TCP distance between runs with and without nullspace damping, per law (log scale)."""
    fig, ax = plt.subplots(figsize=(WIDTH, 3.2))
    try:
        for label, t, gap in series:
            ax.semilogy(t, np.maximum(gap * 1e3, 1e-9), lw=1.2, label=label)
        ax.axhline(bound * 1e3, color="k", ls="--", lw=0.8, label=f"{bound * 1e3:g} mm")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("TCP distance (mm)")
        ax.set_ylim(1e-6, None)
        ax.grid(True, lw=0.3, which="both")
        ax.legend(fontsize=7, loc="upper right")
        ax.set_title("Task 16: TCP path with vs without nullspace damping", fontsize=10)
        fig.subplots_adjust(left=0.11, right=0.97, top=0.9, bottom=0.15)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI, format="png")
    finally:
        plt.close(fig)


def save_figure(scenario: Scenario, gains: ResolvedGains, tr: Trajectory, path: Path) -> None:
    fig = figure(scenario, gains, tr)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=DPI, format="png")
    finally:
        plt.close(fig)
