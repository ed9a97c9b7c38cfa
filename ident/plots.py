"""The validation figure: measured against predicted joint torque (matplotlib, Agg)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from armgen.output import atomic_file  # noqa: E402

PANEL_HEIGHT = 2.2
WIDTH = 7.5
DPI = 90


def save_validation(validation, path, title: str) -> None:
    """One panel per joint: the logged torque and the one the fitted base parameters predict, with rms %."""
    n = validation.measured.shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(WIDTH, PANEL_HEIGHT * n + 0.6), sharex=True, squeeze=False)
    t = validation.t
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, validation.measured[:, i], ".", ms=1.5, color="0.3", label="measured")
        ax.plot(t, validation.predicted[:, i], ".", ms=1.0, color="C3", label="predicted")
        ax.set_ylabel(f"tau{i + 1} (N m)")
        ax.set_title(f"joint {i + 1}: rms error {validation.rms_pct_joint[i]:.3g} %", fontsize=9, loc="left")
    axes[0, 0].legend(loc="upper right", fontsize=8, markerscale=6)
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"{title}: rms error {validation.rms_pct:.3g} % ({validation.source})", fontsize=10)
    fig.tight_layout()
    with atomic_file(path) as tmp:
        fig.savefig(tmp, format="png", dpi=DPI, metadata={"Software": None})
    plt.close(fig)
