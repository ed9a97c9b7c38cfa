"""Base parameters from a log by least squares: the torque path and the momentum (q̈-free) path.

Both paths stack rows of the robot's generated base regressors (``sim.model.GeneratedModel(robot)``,
batched through the generated C) and solve A theta_b = b by least squares (docs/identification.md).

Torque path: tau = Y_b(q, dq, ddq) theta_b. tau_k is held over [t_k, t_k+1), so each row pairs tau_k
with the step's mean acceleration (dq_k+1 - dq_k) / dt at its mid-state (ident/signals.py); a log with
ddq columns is used sample by sample (tau_k with ddq_k).

Momentum path: with p = Y_p theta_b = M dq and Y_h theta_b = C^T dq - g - tau_friction,
tau = d/dt (Y_p theta_b) - Y_h theta_b, integrated over consecutive windows [t_a, t_b]::

    (Y_p(t_b) - Y_p(t_a) - int_a^b Y_h dt) theta_b = int_a^b tau dt = sum_{k=a}^{b-1} tau_k dt

from q and dq only (Y_h's integral trapezoidal).

Slow samples (a joint slower than min_speed, or a velocity sign change within the step) are left out:
there Coulomb friction sticks or chatters and no sign(dq) model holds. With a cut-off, the low-pass F
(ident/signals.py) is applied to the rows and tau alike (F[tau] = F[Y_b] theta_b, F linear), the held
torque first averaged pairwise for the momentum path (a held signal at t_k as a low-pass sees it), rows
within the filter's reach of a slow sample and of the ends dropped, and every ``decimate``-th kept.

The solution: theta_b, standard errors sqrt(diag(sigma^2 (A^T A)^-1)) with
sigma^2 = |b - A theta_b|^2 / (rows - nb) (ordinary least squares), the relative standard errors in %,
the 2-norm condition number of A, and the rms residual (N m; for the momentum path, of the window
integrals divided by the window length: a mean torque).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from scipy import integrate

from .log import Log, LogError
from .signals import FUSION_WINDOW, Filter, block_means, fused_angles, step_states, velocities

PATHS = ("torque", "momentum")


class FitError(LogError):
    """The log holds the right columns but cannot give the base parameters (too short, not exciting)."""


@dataclass(frozen=True)
class Identification:
    """The parameter layout of a robot's generated regressors (its manifest's "identification" section)."""

    names: tuple[str, ...]  # theta, 6 n entries: m, mx, zz per link, then fv, fc, fo per joint
    units: tuple[str, ...]
    base_names: tuple[str, ...]  # theta_b
    base_units: tuple[str, ...]
    K: np.ndarray  # (nb, 6 n), theta_b = K theta
    K_exact: tuple[tuple[Fraction, ...], ...]

    @property
    def nb(self) -> int:
        return len(self.base_names)


def identification(model) -> Identification:
    """The "identification" section of the model's manifest (api/<robot>.json): theta's names and units, the
    base parameters' names (each has its pivot column's unit) and K, exact."""
    sec = model.api.data["identification"]
    names = tuple(p["name"] for p in sec["parameters"])
    units = tuple(p["unit"] for p in sec["parameters"])
    base = sec["base"]
    K_exact = tuple(tuple(Fraction(x) for x in row) for row in base["K"])
    unit_of = dict(zip(names, units))
    return Identification(
        names=names,
        units=units,
        base_names=tuple(base["names"]),
        base_units=tuple(unit_of[p] for p in base["pivots"]),
        K=np.array([[float(x) for x in row] for row in K_exact]),
        K_exact=K_exact,
    )


MIN_SPEED = 0.02  # rad/s: samples slower than this (any joint) are left out (Coulomb friction's stick)
WINDOW = 0.02  # s: the momentum path's integration window (shorter windows lose fewer to the slow samples)
AVERAGE = 10  # held steps: the torque path's boxcar over rows and torques (signals.block_means)


@dataclass(frozen=True)
class Settings:
    path: str = "torque"
    cutoff: float | None = None  # Hz: the parallel low-pass F on rows and tau; None: none
    order: int = 4
    decimate: int | None = None  # keep every k-th row; None: 1 without F, about fs / (2 cutoff) with it
    window: float = WINDOW  # momentum path, s
    min_speed: float = MIN_SPEED  # rad/s; 0 keeps every sample
    average: int = AVERAGE  # torque path without logged ddq: boxcar width in held steps (1: none)
    fusion: float = FUSION_WINDOW  # s: angles fused with logged velocities over this window (0: off)

    def step(self, fs: float) -> int:
        if self.decimate is not None:
            return self.decimate
        if self.cutoff is None:
            return max(1, self.average // 2)
        return max(1, int(fs / (2 * self.cutoff)))

    def window_samples(self, fs: float) -> int:
        return max(2, int(round(self.window * fs)))


@dataclass(frozen=True)
class Rows:
    A: np.ndarray  # (rows, nb)
    b: np.ndarray  # (rows,)
    n: int  # joints: rows are sample-major, joint-minor
    t: np.ndarray  # time of each kept sample (torque path: the step's start; momentum: the window's end)
    scale: float  # residuals are divided by it for the rms (1 for torques, the window length for momentum)
    sources: dict[str, str] = field(default_factory=dict)
    dropped: float = 0.0  # fraction of samples (or windows) left out as too slow


def _filter(log: Log, settings: Settings) -> Filter:
    try:
        return Filter(fs=1.0 / log.dt, cutoff=settings.cutoff, order=settings.order)
    except ValueError as exc:
        raise FitError(log.path, "--cutoff", str(exc)) from None


def _held(tau: np.ndarray) -> np.ndarray:
    """Pairwise mean (tau_k-1 + tau_k) / 2 of held samples (the first sample kept): the held signal at t_k
    as a low-pass sees it (filtering the samples themselves would delay it by half a step)."""
    out = tau.copy()
    out[1:] = 0.5 * (tau[1:] + tau[:-1])
    return out


def _dilate(slow: np.ndarray, reach: int) -> np.ndarray:
    """slow, widened by reach samples each way (what a filter of that reach spreads a bad sample over)."""
    if reach <= 0 or not slow.any():
        return slow
    return np.convolve(slow.astype(float), np.ones(2 * reach + 1), mode="same") > 0.5


def _slow(dq: np.ndarray, min_speed: float) -> np.ndarray:
    """Samples where a joint moves slower than min_speed (there Coulomb friction sticks or chatters and no
    sign(dq) model holds)."""
    return (np.abs(dq) < min_speed).any(axis=1) if min_speed > 0 else np.zeros(dq.shape[0], bool)


def min_rows(log: Log, settings: Settings, nb: int) -> int:
    """The fewest log rows that can give more equations than base parameters."""
    filt = _filter(log, settings)
    per = settings.step(filt.fs) if settings.path == "torque" else settings.window_samples(filt.fs)
    samples = nb // log.dof + 1  # kept samples (or windows) so that samples * n > nb
    return max(2 * filt.edge + per * samples + 2, filt.min_rows, 5)


def check_length(log: Log, settings: Settings, nb: int) -> None:
    need = min_rows(log, settings, nb)
    if log.rows < need:
        raise FitError(
            log.path,
            "t",
            f"{log.rows} rows are too few for {nb} base parameters: the {settings.path} path at "
            f"{1 / log.dt:g} Hz needs at least {need}",
        )


def angles(log: Log, dq: np.ndarray, settings: Settings) -> tuple[np.ndarray, str]:
    """The angles the regressors are evaluated at: fused with the logged velocities (signals.fused_angles)
    when the log has velocities but no accelerations (a log with ddq holds exact signals), else as logged."""
    if settings.fusion > 0 and log.dq is not None and log.ddq is None:
        how = f"fused with the logged dq over {settings.fusion:g} s (complementary: ident/signals.py)"
        return fused_angles(log.q, dq, log.dt, settings.fusion), how
    return log.q, "logged"


def torque_rows(model, log: Log, settings: Settings, decimate: int | None = None) -> Rows:
    """Rows Y_b theta_b = tau: per held step (mid-state, mean acceleration; boxcar-averaged over
    settings.average steps, rows and torques alike) or, with logged ddq, per sample."""
    filt = _filter(log, settings)
    dq, dq_source = velocities(log.q, log.dq, filt)
    q_log, q_source = angles(log, dq, settings)
    width = 1
    if log.ddq is not None:
        q, v, a, tau, t = q_log, dq, log.ddq, log.tau, log.t
        slow = _slow(dq, settings.min_speed)
        sources = {"q": q_source, "dq": dq_source, "ddq": "logged (paired with tau_k at t_k)"}
    else:
        q, v, a = step_states(q_log, dq, log.dt)
        tau, t = log.tau[:-1], log.t[:-1]
        slow = _slow(dq, settings.min_speed)
        slow = slow[1:] | slow[:-1] | (np.sign(dq[1:]) != np.sign(dq[:-1])).any(axis=1)
        width = settings.average if filt.cutoff is None else 1
        how = f", averaged over {width} steps with the torques" if width > 1 else ""
        sources = {
            "q": q_source,
            "dq": dq_source,
            "ddq": f"(dq_k+1 - dq_k) / dt at the step's mid-state (tau_k held){how}",
        }
    Y = np.asarray(model.base_torque_regressor(q, v, a))
    if width > 1:
        Y, tau, t = block_means(Y, width), block_means(tau, width), t[: t.size - width + 1]
        slow = block_means(slow.astype(float), width) > 0
    if filt.cutoff is not None:
        Y, tau = filt(Y), filt(tau)
        slow = _dilate(slow, filt.edge)
    keep = ~slow
    keep[: filt.edge] = False
    keep[keep.size - filt.edge :] = False
    idx = np.flatnonzero(keep)[:: decimate or settings.step(filt.fs)]
    nb = Y.shape[-1]
    return Rows(
        A=Y[idx].reshape(-1, nb),
        b=tau[idx].reshape(-1),
        n=log.dof,
        t=t[idx],
        scale=1.0,
        sources=sources,
        dropped=float(slow.mean()),
    )


def momentum_rows(model, log: Log, settings: Settings) -> Rows:
    """Rows (Y_p(t_b) - Y_p(t_a) - int Y_h) theta_b = int tau over windows with no slow sample."""
    filt = _filter(log, settings)
    dq, dq_source = velocities(log.q, log.dq, filt)
    q, q_source = angles(log, dq, settings)
    Yp, Yh = (np.asarray(x) for x in model.base_momentum_regressor(q, dq))
    dt = log.dt
    slow = _slow(dq, settings.min_speed)
    slow[1:] |= (np.sign(dq[1:]) != np.sign(dq[:-1])).any(axis=1)
    if filt.cutoff is None:  # the held torque's integral, exactly: sum of tau_k dt
        It = np.concatenate([np.zeros((1, log.dof)), np.cumsum(log.tau[:-1] * dt, axis=0)])
    else:
        Yp, Yh = filt(Yp), filt(Yh)
        It = integrate.cumulative_trapezoid(filt(_held(log.tau)), dx=dt, axis=0, initial=0.0)
        slow = _dilate(slow, filt.edge)
    Ih = integrate.cumulative_trapezoid(Yh, dx=dt, axis=0, initial=0.0)
    w = settings.window_samples(filt.fs)
    a = np.arange(filt.edge, log.rows - filt.edge - w, w)
    b = a + w
    count = np.concatenate([[0], np.cumsum(slow)])
    clean = (count[b + 1] - count[a]) == 0
    dropped = 1.0 - float(clean.mean()) if clean.size else 1.0
    a, b = a[clean], b[clean]
    A = (Yp[b] - Yp[a]) - (Ih[b] - Ih[a])
    nb = Yp.shape[-1]
    return Rows(
        A=A.reshape(-1, nb),
        b=(It[b] - It[a]).reshape(-1),
        n=log.dof,
        t=log.t[b],
        scale=w * dt,
        sources={"q": q_source, "dq": dq_source, "ddq": "none (momentum path)"},
        dropped=dropped,
    )


def rows_for(model, log: Log, settings: Settings) -> Rows:
    return (torque_rows if settings.path == "torque" else momentum_rows)(model, log, settings)


@dataclass(frozen=True)
class Solution:
    theta_b: np.ndarray
    std: np.ndarray
    cov: np.ndarray
    condition: float
    rms: float  # N m, over every row
    rms_joint: np.ndarray  # (n,)
    rows: int
    sigma: float

    @property
    def rel_std_pct(self) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.theta_b != 0, 100 * self.std / np.abs(self.theta_b), np.inf)


def solve(rows: Rows, names: tuple[str, ...], where: str = "<log>") -> Solution:
    """Least squares on the stacked rows, with standard errors; FitError if the rows do not determine theta_b."""
    A, b = rows.A, rows.b
    m, nb = A.shape
    if m <= nb:
        why = (
            f" after leaving out the {100 * rows.dropped:.0f} % of samples where a joint moves slower than "
            "min_speed (or within the filter's reach of one)"
            if rows.dropped
            else ""
        )
        raise FitError(where, "t", f"{m} equations for {nb} base parameters{why}: the log is too short")
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    tol = s[0] * max(m, nb) * np.finfo(float).eps * 1e3
    if s[-1] <= tol:
        weak = np.argsort(-np.abs(Vt[-1]))[:3]
        raise FitError(
            where,
            "<regressor>",
            f"rank {int((s > tol).sum())} < {nb} base parameters: the log does not excite "
            f"{', '.join(names[k] for k in weak)} (does every joint move, in both directions?)",
        )
    theta = Vt.T @ ((U.T @ b) / s)
    r = b - A @ theta
    sigma2 = float(r @ r) / (m - nb)
    cov = sigma2 * (Vt.T / s**2) @ Vt
    res = r.reshape(-1, rows.n) / rows.scale
    return Solution(
        theta_b=theta,
        std=np.sqrt(np.diag(cov)),
        cov=cov,
        condition=float(s[0] / s[-1]),
        rms=float(np.sqrt(np.mean(res**2))),
        rms_joint=np.sqrt(np.mean(res**2, axis=0)),
        rows=m,
        sigma=float(np.sqrt(sigma2)),
    )


@dataclass(frozen=True)
class Validation:
    t: np.ndarray
    measured: np.ndarray  # (samples, n): F[tau] on the validation segment
    predicted: np.ndarray  # F[Y_b] theta_b
    rms_pct: float  # 100 rms(measured - predicted) / rms(measured), every joint
    rms_pct_joint: np.ndarray
    source: str


def validate(model, log: Log, theta_b: np.ndarray, settings: Settings, source: str) -> Validation:
    """Torque predicted by theta_b against the logged torque (torque-path rows, every kept step)."""
    rows = torque_rows(model, log, settings, decimate=1)
    n = log.dof
    meas = rows.b.reshape(-1, n)
    pred = (rows.A @ theta_b).reshape(-1, n)
    if meas.shape[0] == 0:
        raise FitError(source, "t", "no sample of the validation segment moves every joint faster than min_speed")
    err = meas - pred
    return Validation(
        t=rows.t,
        measured=meas,
        predicted=pred,
        rms_pct=float(100 * np.sqrt(np.mean(err**2)) / np.sqrt(np.mean(meas**2))),
        rms_pct_joint=100 * np.sqrt(np.mean(err**2, axis=0)) / np.sqrt(np.mean(meas**2, axis=0)),
        source=source,
    )


def fit(model, log: Log, settings: Settings, names: tuple[str, ...]) -> tuple[Solution, Rows]:
    check_length(log, settings, len(names))
    rows = rows_for(model, log, settings)
    return solve(rows, names, log.path), rows
