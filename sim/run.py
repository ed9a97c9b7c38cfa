"""One scenario run: resolve gains, check the sampled limits, draw noise, call the C loop once.

A run that still goes non-finite is diagnosed from the rows recorded before
it: which quantity left its range first, how fast it grew, and which limit
(sim.gains) the state it reached breaks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from . import native
from .gains import ResolvedGains, check_sampled_limits, damping_terms, resolve
from .model import generated_model
from .noise import measurement_noise
from .scenario import MAX_ANGLE, MAX_SPEED, Scenario, ScenarioError
from .trajectory import Trajectory, from_record


@dataclass(frozen=True)
class Run:
    scenario: Scenario
    gains: ResolvedGains
    trajectory: Trajectory
    wall_seconds: float  # time spent in the C loop (sim_run: the steps only)
    outputs_seconds: float = 0.0  # time spent deriving the output columns (sim_outputs)


def loop_of(scenario: Scenario) -> native.NativeLoop:
    """The loop library of the scenario's robot (its generated folder: sim.api)."""
    try:
        return native.for_robot(scenario.robot, scenario.generated)
    except native.SimulationError as exc:
        raise native.SimulationError(f"{scenario.path}: robot: {exc}") from None


def robot_parameters(scenario: Scenario) -> np.ndarray:
    """The robot's parameters in the layout of its generated code (the manifest's "params")."""
    return loop_of(scenario).api.param_vector(scenario.robot)


class _NO_LAW:
    inputs: tuple[str, ...] = ()


def _flat(a):
    return None if a is None else np.ascontiguousarray(a, dtype=np.float64).ravel()


def loop_config(scenario: Scenario, gains: ResolvedGains, noise: dict) -> dict:
    """sim_config fields (sim/csrc/sim_loop.h) for this run; the controller's code is its
    robot's (the manifest's table). A law taking b (the friction it compensates) gets the
    scenario's controller.friction, else the plant's joint damping."""
    loop = loop_of(scenario)
    friction = gains.friction
    if friction is None and "b" in loop.api.controllers.get(gains.controller, _NO_LAW).inputs:
        friction = scenario.joint_damping if scenario.controller.friction is None else scenario.controller.friction
    cfg = {
        "dt": scenario.dt,
        "params": loop.api.param_vector(scenario.robot),
        "joint_damping": _flat(scenario.joint_damping),
        "controller": loop.controller_code(gains.controller),
        "q_d": _flat(gains.q_d),
        "K_p": _flat(gains.K_p),
        "K_d": _flat(gains.K_d),
        "x_d": _flat(gains.x_d),
        "R_d": _flat(gains.R_d),
        "K": _flat(gains.K),
        "D": _flat(gains.D),
        "D_null": _flat(gains.D_null),
        "k_s": gains.k_s,
        "m_threshold": gains.m_threshold,
        "eps": gains.eps,
        "lam": gains.lam,
        "friction": _flat(friction),
        "K_I": _flat(gains.K_I),
        "noise_q": _flat(noise["q"]),
        "noise_dq": _flat(noise["dq"]),
        "wall_enabled": 0,
    }
    if scenario.wall is not None:
        w = scenario.wall
        cfg.update(
            wall_enabled=1, wall_point=w.point, wall_normal=w.normal, wall_stiffness=w.stiffness, wall_damping=w.damping
        )
    return cfg


def simulate(scenario: Scenario) -> Run:
    """Run the whole scenario in one C call. Raises native.SimulationError on
    failure, one line starting with the scenario's path."""
    loop = loop_of(scenario)
    model = generated_model(scenario.robot, scenario.generated)
    gains = resolve(scenario, model)
    check_sampled_limits(scenario, model, gains)
    noise = measurement_noise(scenario.noise, scenario.dof, scenario.n_steps, scenario.dt)
    cfg = loop_config(scenario, gains, noise)
    timings: dict = {}
    try:
        record = native.run(loop, cfg, scenario.q0, scenario.dq0, scenario.n_steps, timings)
    except native.SimulationError as exc:
        message = f"{scenario.path}: {exc}"
        if exc.status == native.SIM_NONFINITE_STATE and exc.record is not None and exc.rows >= 1:
            try:
                with np.errstate(all="ignore"):  # the record holds huge values by construction
                    message = diagnose_divergence(scenario, model, gains, exc.record, exc.rows)
            except (ArithmeticError, ValueError, np.linalg.LinAlgError):
                pass  # keep the loop's own line rather than lose the error
        raise native.SimulationError(message) from None
    return Run(
        scenario=scenario,
        gains=gains,
        trajectory=from_record(record, scenario.dt),
        wall_seconds=timings["loop"],
        outputs_seconds=timings["outputs"],
    )


# What each recorded quantity is, its unit and the scale below which it counts as in range.
_QUANTITIES = (
    ("q", "joint {j}'s angle", "rad", 1.0),
    ("dq", "joint {j}'s speed", "rad/s", 1.0),
    ("tau", "joint {j}'s torque", "N m", 1.0),
)


def diagnose_divergence(scenario: Scenario, model, gains: ResolvedGains, record: dict, rows: int) -> str:
    """One line for a run whose state went non-finite after `rows` finite rows:
    which quantity diverged first, how, and why if a limit at its last state says."""
    dt, last = scenario.dt, rows - 1
    first = None  # (row, name, index) of the earliest quantity beyond 1e3 x its early scale
    for name, _, _, floor in _QUANTITIES:
        series = np.abs(record[name][:rows])
        early = np.maximum(np.max(series[: max(1, rows // 10)], axis=0), floor)
        for j in range(series.shape[1]):
            beyond = np.nonzero(series[:, j] > 1e3 * early[j])[0]
            if beyond.size and (first is None or beyond[0] < first[0]):
                first = (int(beyond[0]), name, j)
    if first is None:  # nothing left its range before the last step: the largest jump
        name, j = max(
            ((n, j) for n, *_ in _QUANTITIES for j in range(record[n].shape[1])),
            key=lambda nj: abs(record[nj[0]][last, nj[1]]) / max(abs(record[nj[0]][0, nj[1]]), 1.0),
        )
        first = (last, name, j)
    row, name, j = first
    label, unit = next((lab, u) for n, lab, u, _ in _QUANTITIES if n == name)
    x = record[name][:rows, j]
    span = min(20, last)
    growth = (abs(x[last]) / max(abs(x[last - span]), 1e-300)) ** (1.0 / span) if span else float("nan")
    flips = span and np.all(np.sign(x[last - span + 1 : last + 1]) != np.sign(x[last - span : last]))
    what = (
        f"{label.format(j=j + 1)} ({name}[{j}]) diverged first: {x[row]:.3g} {unit} at t={row * dt:g} s"
        + (f", {x[last]:.3g} at t={last * dt:g} s" if span else "")
        + (f", x{growth:.3g} per step" if span and np.isfinite(growth) else "")
        + (" with its sign flipping every step (a step-to-step, sampled-loop instability)" if flips else "")
    )
    # Why: the limits at the last state before it left its range, still inside the input rules' bounds.
    inside = (np.max(np.abs(record["q"][: row + 1]), axis=1) <= MAX_ANGLE) & (
        np.max(np.abs(record["dq"][: row + 1]), axis=1) <= MAX_SPEED
    )
    onset = int(np.nonzero(inside)[0][-1]) if inside.any() else 0
    field, why = _cause(scenario, model, gains, record["q"][onset], record["tau"][onset], onset * dt)
    return f"{scenario.path}: {field}: the state became non-finite at t={rows * dt:g} s; {what}; {why}"


def _cause(scenario: Scenario, model, gains: ResolvedGains, q, tau, t: float) -> tuple[str, str]:
    """(field, reason) from the limits at the state q (time t) where the divergence set in."""
    where = f"t={t:g} s, q = [{', '.join(f'{v:.3g}' for v in q)}]"
    q = np.clip(q, -MAX_ANGLE, MAX_ANGLE)
    try:
        check_sampled_limits(scenario, model, gains, points=[(where, q)])
        minv = np.linalg.inv(np.asarray(model.mass_matrix(q)))
    except ScenarioError as exc:
        return exc.field, f"why: it {exc.problem}"
    except np.linalg.LinAlgError:
        return "run", f"M(q) is singular at {where}, so no limit can be evaluated there"
    stiffness, field = None, "controller.K"
    if gains.controller in ("joint_pd", "joint_pd_uncompensated"):
        stiffness, field = gains.K_p, "controller.K_p"
    elif gains.K is not None:
        jt = np.asarray(model.jacobian(q))[: gains.K.shape[0]]  # planar: the translational rows
        stiffness = jt.T @ gains.K @ jt
    if stiffness is not None:
        damping = sum((d.matrix for d in damping_terms(scenario, model, gains, q)), np.zeros_like(minv))
        friction = np.diag(scenario.joint_damping)
        grows = _sampled_loop_growth(minv, stiffness, damping, friction, scenario.dt)
        if grows > 1.0 + 1e-9 and _sampled_loop_growth(minv, 0 * stiffness, damping, friction, scenario.dt) <= 1 + 1e-9:
            omega = float(np.sqrt(np.max(np.abs(np.linalg.eigvals(minv @ stiffness)))))
            return field, (
                f"why: linearized at {where}, the loop with its torque held over each step has a mode "
                f"growing x{grows:.4g} per step, and none without {field.split('.')[1]}: the held spring "
                f"(dt * omega = {scenario.dt * omega:.3g}, omega = {omega:.3g} rad/s) lags by half a step, "
                "which the damping there does not make up for; lower it or dt, or raise the damping"
            )
    return "run", (
        f"why unknown: linearized at {where} the sampled loop is stable; the torque there was "
        f"{np.max(np.abs(tau)):.3g} N m"
    )


def _sampled_loop_growth(minv, stiffness, damping, friction, dt: float) -> float:
    """Spectral radius of one step of the loop linearized with M frozen: the plant
    M q'' = tau - B q' integrated exactly over the step, tau = -K q - D q' held (zero-order hold)."""
    n = minv.shape[0]
    aug = np.zeros((3 * n, 3 * n))
    aug[:n, n : 2 * n] = np.eye(n)
    aug[n : 2 * n, n : 2 * n] = -minv @ friction
    aug[n : 2 * n, 2 * n :] = minv
    step = scipy.linalg.expm(aug * dt)  # [[Phi, Gamma], [0, I]] (Van Loan)
    phi, gamma = step[: 2 * n, : 2 * n], step[: 2 * n, 2 * n :]
    closed = phi - gamma @ np.hstack([stiffness, damping])
    return float(np.max(np.abs(np.linalg.eigvals(closed))))
