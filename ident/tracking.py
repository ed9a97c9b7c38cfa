"""A plant robot following an excitation under computed-torque control: the identification log.

The run follows the simulator's conventions (sim/README.md, sim/csrc/sim_loop.c): a fixed step dt,
rows k = 0 .. n_steps at t_k = k dt; row k holds the plant's state x_k = (q_k, dq_k), the measurement
y_k = x_k + noise_k and the torque tau_k = law(y_k, t_k), held over [t_k, t_k+1) (zero-order hold; the
last row's torque is computed too); classic RK4 integrates the plant over each step with tau_k held.

Plant (the robot file `plant`, e.g. a perturbed arm): its rigid-body model from the generated code
(sim.model: forward_dynamics), plus joint friction and an offset the rigid-body model lacks,

    M(q) ddq + c(q, dq) + g(q) = tau - fv dq - fc sign(dq) - fo,

fv the plant file's damping (or `viscous`), fc `coulomb` and fo `offset` (default 0): the torque model
of derive.regressor's theta, tau = M ddq + c + g + fv dq + fc sign(dq) + fo.

Controller (computed torque on the NOMINAL robot, the one the user believes in; default the plant),
on the measurement (q_m, dq_m) and the excitation's q_d, dq_d, ddq_d at t_k:

    tau_k = M_n(q_m) (ddq_d + K_d (dq_d - dq_m) + K_p (q_d - q_m)) + c_n(q_m, dq_m) + g_n(q_m) + fv_n dq_m

(fv_n the nominal file's damping; with the plant equal to the nominal model and no noise the error
obeys e'' + K_d e' + K_p e = 0 up to the hold). Default gains K_p = 400 I, K_d = 40 I (a double
pole at 20 rad/s, K_d dt = 0.04 at 1 ms). The start state is the excitation's at t = 0.

Measurement noise is sim.noise.measurement_noise of a sim.scenario.Noise (e.g. the noise block of
sim/scenarios/task11_observer_noise.yaml), so a seed gives the simulator's very samples.

The result is a sim.trajectory.Trajectory (sim.trajectory.write_csv writes the simulator's CSV):
q, dq the plant's true state, q_meas, dq_meas the measured one, tau the commanded torque,
tau_friction = -(fv dq + fc sign(dq) + fo) at the true state, tau_task = tau, pose / tcp_velocity /
manipulability from the plant's generated fk, tcp_velocity, manipulability(_report) (NaN where the
robot has no manipulability_report), and zero observer and contact columns (no observer, no wall).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.noise import measurement_noise
from sim.scenario import Noise
from sim.trajectory import Trajectory

from .excitation import Excitation

DEFAULT_DT = 1e-3
DEFAULT_KP = 400.0  # 1/s^2: (20 rad/s)^2
DEFAULT_KD = 40.0  # 1/s: 2 x 20 rad/s (critically damped)


class TrackingError(ValueError):
    """A tracking run asked for inconsistently (joint counts, step, gains, noise); one line."""


@dataclass(frozen=True)
class Friction:
    """The plant's joint friction and offset per joint: fv dq + fc sign(dq) + fo."""

    viscous: np.ndarray
    coulomb: np.ndarray
    offset: np.ndarray

    def torque(self, dq: np.ndarray) -> np.ndarray:
        return self.viscous * dq + self.coulomb * np.sign(dq) + self.offset


def _per_joint(name: str, value, n: int, default) -> np.ndarray:
    if value is None:
        value = default
    arr = np.asarray(value, dtype=np.float64)
    try:
        arr = np.broadcast_to(arr, (n,)).copy()
    except ValueError:
        raise TrackingError(f"{name}: expected a number or {n} numbers, got shape {arr.shape}") from None
    if not np.all(np.isfinite(arr)):
        raise TrackingError(f"{name}: must be finite, got {arr.tolist()}")
    return arr


def _gain(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    elif arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n) or not np.all(np.isfinite(arr)):
        raise TrackingError(f"{name}: expected a number, {n} numbers or an {n}x{n} matrix of finite numbers")
    return arr


def plant_friction(plant, viscous=None, coulomb=None, offset=None) -> Friction:
    """fv (default the plant file's damping), fc and fo (default 0), per joint."""
    n = plant.dof
    return Friction(
        viscous=_per_joint("viscous", viscous, n, [float(link.damping) for link in plant.links]),
        coulomb=_per_joint("coulomb", coulomb, n, 0.0),
        offset=_per_joint("offset", offset, n, 0.0),
    )


def track(
    plant,
    excitation: Excitation,
    *,
    nominal=None,
    duration: float | None = None,
    dt: float = DEFAULT_DT,
    K_p=DEFAULT_KP,
    K_d=DEFAULT_KD,
    viscous=None,
    coulomb=None,
    offset=None,
    noise: Noise | None = None,
    plant_generated=None,
    nominal_generated=None,
) -> Trajectory:
    """Simulate `plant` (a derive.robot.Robot) following `excitation` for `duration` seconds (default
    two periods) under computed torque on `nominal` (default: the plant itself); see the module doc."""
    from sim.model import generated_model

    nominal = plant if nominal is None else nominal
    n = plant.dof
    if nominal.dof != n or excitation.joints != n:
        raise TrackingError(
            f"joint counts differ: plant {plant.name} {n}, nominal {nominal.name} {nominal.dof}, "
            f"excitation {excitation.joints}"
        )
    dt = float(dt)
    if not (math.isfinite(dt) and 1e-9 <= dt <= 1.0):
        raise TrackingError(f"dt: must lie in [1e-9, 1] s, got {dt!r}")
    duration = 2 * excitation.period if duration is None else float(duration)
    steps = round(duration / dt) if math.isfinite(duration) else 0
    if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(duration, dt) or steps > 5_000_000:
        raise TrackingError(f"duration: must be a whole number (1 .. 5e6) of steps dt={dt:g}, got {duration!r}")
    if noise is not None:
        for key in ("q", "dq"):
            channel = getattr(noise, key)
            if channel is not None:
                hold = channel.sample_time / dt
                if abs(hold - round(hold)) > 1e-9 * hold or round(hold) < 1:
                    raise TrackingError(
                        f"noise.{key}.sample_time: {channel.sample_time:g} s is not whole steps dt={dt:g}"
                    )
                if channel.power.shape != (n,):
                    raise TrackingError(f"noise.{key}.power: expected {n} values, got {channel.power.shape}")
    kp, kd = _gain("K_p", K_p, n), _gain("K_d", K_d, n)
    friction = plant_friction(plant, viscous, coulomb, offset)
    fv_nominal = np.array([float(link.damping) for link in nominal.links])
    plant_model = generated_model(plant, plant_generated)
    nominal_model = (
        plant_model if nominal is plant and nominal_generated is None else generated_model(nominal, nominal_generated)
    )

    t = np.arange(steps + 1) * dt
    q_d, dq_d, ddq_d = excitation.evaluate(t)
    drawn = measurement_noise(noise, n, steps, dt)
    noise_q = np.zeros((steps + 1, n)) if drawn["q"] is None else drawn["q"]
    noise_dq = np.zeros((steps + 1, n)) if drawn["dq"] is None else drawn["dq"]

    q = np.empty((steps + 1, n))
    dq = np.empty((steps + 1, n))
    q_meas = np.empty((steps + 1, n))
    dq_meas = np.empty((steps + 1, n))
    tau = np.empty((steps + 1, n))
    mcg = nominal_model.mass_coriolis_gravity
    fd = plant_model.forward_dynamics
    fv, fc, fo = friction.viscous, friction.coulomb, friction.offset
    h, half, sixth = dt, 0.5 * dt, dt / 6.0

    def accel(x_q, x_dq, u):
        return fd(x_q, x_dq, u - fv * x_dq - fc * np.sign(x_dq) - fo)

    xq, xdq = q_d[0].copy(), dq_d[0].copy()
    for k in range(steps + 1):
        q[k], dq[k] = xq, xdq
        qm = xq + noise_q[k]
        dqm = xdq + noise_dq[k]
        q_meas[k], dq_meas[k] = qm, dqm
        mass, c, g = mcg(qm, dqm)
        u = mass @ (ddq_d[k] + kd @ (dq_d[k] - dqm) + kp @ (q_d[k] - qm)) + c + g + fv_nominal * dqm
        if not np.all(np.isfinite(u)):
            raise TrackingError(f"t={k * dt:g} s: the controller's torque is not finite (the run diverged)")
        tau[k] = u
        if k == steps:
            break
        # Classic RK4 with u held over the step.
        a1 = accel(xq, xdq, u)
        v2 = xdq + half * a1
        a2 = accel(xq + half * xdq, v2, u)
        v3 = xdq + half * a2
        a3 = accel(xq + half * v2, v3, u)
        v4 = xdq + h * a3
        a4 = accel(xq + h * v3, v4, u)
        xq = xq + sixth * (xdq + 2.0 * v2 + 2.0 * v3 + v4)
        xdq = xdq + sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        if not (np.all(np.isfinite(xq)) and np.all(np.isfinite(xdq))):
            raise TrackingError(f"t={(k + 1) * dt:g} s: the plant's state became non-finite (the run diverged)")

    rows = steps + 1
    if "manipulability_report" in plant_model.functions:
        report = np.asarray(plant_model.manipulability_report(q), dtype=np.float64).reshape(rows)
    else:
        report = np.full(rows, np.nan)
    return Trajectory(
        t=t,
        q=q,
        dq=dq,
        q_meas=q_meas,
        dq_meas=dq_meas,
        tau=tau,
        tau_task=tau.copy(),
        tau_hat=np.zeros((rows, n)),
        tau_contact=np.zeros((rows, n)),
        tau_friction=-friction.torque(dq),
        pose=np.asarray(plant_model.fk(q)),
        tcp_velocity=np.asarray(plant_model.tcp_velocity(q, dq)),
        contact_force=np.zeros((rows, 2)),
        penetration=np.zeros(rows),
        manipulability=np.asarray(plant_model.manipulability(q), dtype=np.float64).reshape(rows),
        manipulability_report=report,
    )


__all__ = ["Friction", "TrackingError", "plant_friction", "track", "DEFAULT_KP", "DEFAULT_KD", "DEFAULT_DT"]
