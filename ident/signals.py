"""Zero-phase low-pass filtering and differentiation of logged signals (scipy.signal).

Torques in a log are held: tau_k acts from t_k to t_k+1 (the simulator's and a digital controller's
zero-order hold). Over that step the acceleration's mean is exactly (dq_k+1 - dq_k) / dt, so the torque
path (ident/fit.py) pairs tau_k with that difference at the step's mid-state: a relation that holds to
O(dt^2) however much tau jumps from step to step (a derivative filter spanning several steps would
smear every jump of a noisy controller's torque into its neighbours).

- dq, when the log has none, is the Savitzky-Golay derivative of q (``savgol_filter(q, W, 3, deriv=1)``,
  W = ``savgol_window``: an eighth of a cut-off period, or SAVGOL_DEFAULT samples without a cut-off);
- the optional low-pass F (``Filter``), a Butterworth of order ``order`` at ``cutoff`` Hz run forwards
  and backwards (``sosfiltfilt``: no phase lag), is applied in parallel to the regressor rows and to tau
  (F[tau] = F[Y] theta holds exactly, F being linear): it removes measurement noise from rows built of
  measured signals. Choose the cut-off relative to the excitation's bandwidth (its highest harmonic):
  CUTOFF_FACTOR times it passes the excitation with |H|^2 > 1 - 1e-5 (order 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

ORDER = 4
CUTOFF_FACTOR = 5.0  # cut-off / excitation bandwidth
DEFAULT_BANDWIDTH = 1.0  # Hz, when neither a cut-off nor a bandwidth is given
SAVGOL_POLYORDER = 3
PAD_PERIODS = 3.0
SAVGOL_DEFAULT = 21  # samples, without a cut-off
SAVGOL_PERIOD_FRACTION = 8  # the differentiator's window: 1/8 of a cut-off period
EDGE_PERIODS = 2.0


@dataclass(frozen=True)
class Filter:
    """The low-pass F: cutoff in Hz (None: no filtering), at sample rate fs (Hz)."""

    fs: float
    cutoff: float | None
    order: int = ORDER

    def __post_init__(self):
        if self.cutoff is not None and not 0 < self.cutoff < self.fs / 2:
            raise ValueError(f"cut-off {self.cutoff:g} Hz must lie in (0, {self.fs / 2:g}) Hz (half the sample rate)")

    @property
    def sos(self):
        return signal.butter(self.order, self.cutoff, btype="low", fs=self.fs, output="sos")

    @property
    def min_rows(self) -> int:
        """The shortest signal sosfiltfilt takes (its default pad length + 1)."""
        if self.cutoff is None:
            return 1
        sos = self.sos
        return 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())) + 1

    @property
    def pad(self) -> int:
        """Samples of odd extension at each end (PAD_PERIODS cut-off periods: the filter's transient dies out
        in the padding, not in the signal; scipy's default of 3 (2 sections + 1) samples is far shorter)."""
        return 0 if self.cutoff is None else int(np.ceil(PAD_PERIODS * self.fs / self.cutoff))

    @property
    def edge(self) -> int:
        """Samples dropped at each end of the rows (EDGE_PERIODS cut-off periods), where the extension's
        mismatch with the signal (its curvature, a derivative estimated there) still shows."""
        return 0 if self.cutoff is None else int(np.ceil(EDGE_PERIODS * self.fs / self.cutoff))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """F[x] along axis 0 (x as is without a cut-off)."""
        if self.cutoff is None:
            return np.asarray(x, dtype=np.float64)
        return signal.sosfiltfilt(self.sos, x, axis=0, padtype="odd", padlen=min(self.pad, x.shape[0] - 1))


def savgol_window(fs: float, cutoff: float | None) -> int:
    """Odd window (samples) of the Savitzky-Golay differentiator: an eighth of a cut-off period (a cubic
    Savitzky-Golay filter of W samples passes up to about 1.25 fs / W, ten times the cut-off), at least 5;
    SAVGOL_DEFAULT samples without a cut-off."""
    if cutoff is None:
        return SAVGOL_DEFAULT
    w = int(round(fs / cutoff / SAVGOL_PERIOD_FRACTION))
    w = max(w, SAVGOL_POLYORDER + 2)
    return w + 1 if w % 2 == 0 else w


def derivative(x: np.ndarray, fs: float, cutoff: float | None, order: int = 1) -> np.ndarray:
    """d/dt (order 1) or d^2/dt^2 (order 2) of a signal along axis 0 by a Savitzky-Golay filter."""
    w = savgol_window(fs, cutoff)
    if x.shape[0] < w:
        raise ValueError(f"{x.shape[0]} samples are fewer than the differentiator's window of {w}")
    return signal.savgol_filter(x, w, SAVGOL_POLYORDER, deriv=order, delta=1.0 / fs, axis=0)


def velocities(q: np.ndarray, dq: np.ndarray | None, filt: Filter) -> tuple[np.ndarray, str]:
    """dq as logged, else the Savitzky-Golay derivative of q; and where it came from."""
    if dq is not None:
        return dq, "logged"
    return derivative(q, filt.fs, filt.cutoff), "Savitzky-Golay derivative of q"


def step_states(q: np.ndarray, dq: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per held step k -> k+1: the mid-state (q, dq means) and the mean acceleration (dq_k+1 - dq_k) / dt."""
    return 0.5 * (q[1:] + q[:-1]), 0.5 * (dq[1:] + dq[:-1]), (dq[1:] - dq[:-1]) / dt


FUSION_WINDOW = 60.0  # s: the complementary fusion's averaging window (0: the logged angles as they are)


def fused_angles(q: np.ndarray, dq: np.ndarray, dt: float, window: float) -> np.ndarray:
    """Angles from measured angles and velocities together: q_hat = I + mean_W(q - I), I the trapezoidal
    integral of dq and mean_W the centred moving mean over window seconds (shrinking at the log's ends).

    A complementary filter: the slow part of q_hat comes from the angle sensor, the fast part from the
    integrated velocity, so angle noise is averaged over W while velocity noise enters only as a random
    walk within W (Task 11's noise: the angle error falls from 0.032 rad to about 0.001 rad over a 20 s
    log). The torque path needs q far more than dq (g(q) is most of the torque). A log whose velocities
    are the controller's own differences of its angles gains nothing (use window 0 there). W is a time,
    not a filter order: a log shorter than W gets I plus one constant per joint (the mean offset)."""
    if window <= 0:
        return q
    integral = np.concatenate([np.zeros((1, q.shape[1])), np.cumsum(0.5 * (dq[1:] + dq[:-1]) * dt, axis=0)])
    gap = q - integral
    half = max(1, int(round(0.5 * window / dt)))
    sums = np.concatenate([np.zeros((1, q.shape[1])), np.cumsum(gap, axis=0)])
    k = np.arange(q.shape[0])
    lo, hi = np.maximum(k - half, 0), np.minimum(k + half + 1, q.shape[0])
    return integral + (sums[hi] - sums[lo]) / (hi - lo)[:, None]


def block_means(x: np.ndarray, width: int) -> np.ndarray:
    """Means of x over `width` consecutive samples along axis 0, one per start sample (rows - width + 1):
    a boxcar applied alike to regressor rows and torques keeps Y theta = tau exact (it is linear) while
    it averages a differentiated velocity's noise over width steps."""
    if width <= 1:
        return x
    sums = np.concatenate([np.zeros((1,) + x.shape[1:]), np.cumsum(x, axis=0)])
    return (sums[width:] - sums[:-width]) / width
