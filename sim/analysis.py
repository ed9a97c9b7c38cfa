"""Key numbers of a run: step responses, contact, observer lag and noise,
nullspace interference, manipulability. Pure post-processing of a
Trajectory; model terms (J, M, g) come from the generated model.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.signal

from .trajectory import Trajectory

SETTLE_BAND = 0.02  # 2 % of the step, the usual settling band


def first_order_lag(u: np.ndarray, k_i: np.ndarray, dt: float, y0=None) -> np.ndarray:
    """Response of y' = K_I (u - y) to u held over each step (exact for a ZOH input).

    This is the observer's ideal behaviour (Problem 2.4.5) and the oracle its
    estimate is compared with."""
    y0 = np.zeros(u.shape[1]) if y0 is None else np.asarray(y0, dtype=float)
    if np.count_nonzero(k_i - np.diag(np.diag(k_i))) == 0:
        # Diagonal gain: one scalar recursion per joint, y[k+1] = a y[k] + (1 - a) u[k].
        y = np.empty_like(u)
        for i, k in enumerate(np.diag(k_i)):
            a = np.exp(-k * dt)
            y[0, i] = y0[i]
            y[1:, i] = scipy.signal.lfilter([1.0 - a], [1.0, -a], u[:-1, i], zi=[a * y0[i]])[0]
        return y
    a = scipy.linalg.expm(-k_i * dt)
    b = np.eye(k_i.shape[0]) - a
    y = np.empty_like(u)
    y[0] = y0
    for k in range(u.shape[0] - 1):
        y[k + 1] = a @ y[k] + b @ u[k]
    return y


def settle_time(t: np.ndarray, error: np.ndarray, band: float) -> float | None:
    """First time after which |error| stays within band; None if it never does."""
    outside = np.nonzero(np.abs(error) > band)[0]
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return None
    return float(t[outside[-1] + 1])


def crossings(error: np.ndarray, band: float) -> int:
    """Sign changes of error, ignoring samples inside +-band: 0 or 1 for a
    non-oscillating response, 2 and more when it swings back and forth."""
    signs = np.sign(error[np.abs(error) > band])
    return int(np.count_nonzero(signs[1:] != signs[:-1]))


def joint_step_response(tr: Trajectory, q0: np.ndarray, q_d: np.ndarray) -> dict:
    """Overshoot (% of the step, worst joint), 2 % settling time, final error."""
    step = q_d - q0
    overshoot, settle, swings = 0.0, 0.0, 0
    for i in range(tr.dof):
        if abs(step[i]) < 1e-9:
            continue
        error = tr.q[:, i] - q_d[i]
        beyond = error * np.sign(step[i])
        overshoot = max(overshoot, 100.0 * max(0.0, beyond.max()) / abs(step[i]))
        ts = settle_time(tr.t, error, SETTLE_BAND * abs(step[i]))
        settle = None if ts is None or settle is None else max(settle, ts)
        swings = max(swings, crossings(error, SETTLE_BAND * abs(step[i])))
    return {
        "overshoot_pct": overshoot,
        "crossings": swings,
        "settle_time_s": settle,
        "final_error_deg": float(np.degrees(np.max(np.abs(tr.q[-1] - q_d)))),
    }


def tcp_step_response(tr: Trajectory, x_d: np.ndarray) -> dict:
    """Overshoot past x_d along the start direction (% of the start distance), 2 % settling."""
    x = tr.pose[:, :2]
    start = x[0] - x_d
    dist0 = float(np.linalg.norm(start))
    along = (x - x_d) @ (start / dist0)
    error = np.linalg.norm(x - x_d, axis=1)
    band = SETTLE_BAND * dist0
    swings = max(crossings(x[:, 0] - x_d[0], band), crossings(x[:, 1] - x_d[1], band))
    return {
        "overshoot_pct": float(100.0 * max(0.0, -along.min()) / dist0),
        "crossings": swings,
        "settle_time_s": settle_time(tr.t, error, SETTLE_BAND * dist0),
        "final_error_m": float(error[-1]),
        "start_distance_m": dist0,
    }


def contact_time(tr: Trajectory) -> float | None:
    hit = np.nonzero(tr.penetration > 0.0)[0]
    return float(tr.t[hit[0]]) if hit.size else None


def observer_lag_error(tr: Trajectory, k_i: np.ndarray, dt: float) -> dict:
    """Estimate against the ideal first-order lag of the true external torque."""
    ideal = first_order_lag(tr.tau_ext, k_i, dt)
    err = tr.tau_hat - ideal
    peak = float(np.abs(ideal).max())
    return {
        "max_error_nm": float(np.abs(err).max()),
        "peak_nm": peak,
        "relative_error": float(np.abs(err).max() / peak) if peak > 0 else None,
        "noise_rms_nm": float(np.sqrt(np.mean(np.sum(err**2, axis=1)))),
    }


def contact_torque_settled(tr: Trajectory, window: float = 1.0) -> np.ndarray:
    """Mean true external torque over the last `window` seconds."""
    return tr.tau_ext[tr.t >= tr.t[-1] - window].mean(axis=0)


def detection_delay(tr: Trajectory, fraction: float = 0.5) -> float | None:
    """Time from first contact until |tau_hat| first reaches `fraction` of the settled contact torque."""
    t_c = contact_time(tr)
    if t_c is None:
        return None
    level = fraction * np.linalg.norm(contact_torque_settled(tr))
    after = (tr.t >= t_c) & (np.linalg.norm(tr.tau_hat, axis=1) >= level)
    hits = np.nonzero(after)[0]
    return float(tr.t[hits[0]] - t_c) if hits.size else None


def translational_jacobians(tr: Trajectory, model) -> np.ndarray:
    return model.jacobian(tr.q)[:, :2, :]


def self_motion_speed(tr: Trajectory, model) -> np.ndarray:
    """|dq - J+ J dq|: the joint speed that moves no TCP (rad/s), per row."""
    jt = translational_jacobians(tr, model)
    gram = jt @ np.transpose(jt, (0, 2, 1))
    task = np.transpose(jt, (0, 2, 1)) @ np.linalg.solve(gram, (jt @ tr.dq[:, :, None]))
    return np.linalg.norm(tr.dq - task[:, :, 0], axis=1)


def nullspace_tcp_acceleration(tr: Trajectory, model) -> np.ndarray:
    """|J M^-1 (tau - tau_task)| per row: TCP acceleration caused by the nullspace torque."""
    jt = translational_jacobians(tr, model)
    mass = model.mass_matrix(tr.q)
    ddq = np.linalg.solve(mass, tr.tau_nullspace[:, :, None])
    return np.abs(jt @ ddq)[:, :, 0].max(axis=1)


def tcp_gap(a: Trajectory, b: Trajectory) -> np.ndarray:
    """Distance (m) between the TCP positions of two runs on the same time grid, per row."""
    return np.linalg.norm(a.pose[:, :2] - b.pose[:, :2], axis=1)


def last_time_above(t: np.ndarray, signal: np.ndarray, level: float) -> float:
    above = np.nonzero(signal > level)[0]
    return float(t[above[-1]]) if above.size else 0.0
