"""One scenario run: resolve gains, draw noise, call the C loop once."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import native
from .gains import ResolvedGains, resolve
from .model import generated_model
from .noise import measurement_noise
from .scenario import Scenario
from .trajectory import Trajectory, from_record


@dataclass(frozen=True)
class Run:
    scenario: Scenario
    gains: ResolvedGains
    trajectory: Trajectory
    wall_seconds: float           # time spent in the C loop (sim_run: the steps only)
    outputs_seconds: float = 0.0  # time spent deriving the output columns (sim_outputs)


def robot_parameters(scenario: Scenario) -> np.ndarray:
    """length[n], mass[n], com[n], inertia[n], gravity: the params layout of the generated code."""
    links = scenario.robot.links
    values = [link.length for link in links] + [link.mass for link in links] + \
             [link.com for link in links] + [link.inertia for link in links] + [scenario.robot.gravity]
    return np.array([float(v) for v in values])


def _flat(a):
    return None if a is None else np.ascontiguousarray(a, dtype=np.float64).ravel()


def loop_config(scenario: Scenario, gains: ResolvedGains, noise: dict) -> dict:
    """sim_config fields (sim/csrc/sim_loop.h) for this run."""
    cfg = {
        "dt": scenario.dt, "params": robot_parameters(scenario), "joint_damping": _flat(scenario.joint_damping),
        "controller": native.CONTROLLER_CODES[gains.controller],
        "q_d": _flat(gains.q_d), "K_p": _flat(gains.K_p), "K_d": _flat(gains.K_d),
        "x_d": _flat(gains.x_d), "K": _flat(gains.K), "D": _flat(gains.D), "D_null": _flat(gains.D_null),
        "k_s": gains.k_s, "m_threshold": gains.m_threshold, "eps": gains.eps, "lam": gains.lam,
        "friction": _flat(gains.friction),
        "K_I": _flat(gains.K_I), "noise_q": _flat(noise["q"]), "noise_dq": _flat(noise["dq"]),
        "wall_enabled": 0,
    }
    if scenario.wall is not None:
        w = scenario.wall
        cfg.update(wall_enabled=1, wall_point=w.point, wall_normal=w.normal,
                   wall_stiffness=w.stiffness, wall_damping=w.damping)
    return cfg


def simulate(scenario: Scenario) -> Run:
    """Run the whole scenario in one C call. Raises native.SimulationError on
    failure, one line starting with the scenario's path."""
    try:
        model = generated_model(scenario.robot)
    except native.SimulationError as exc:
        raise native.SimulationError(f"{scenario.path}: robot: {exc}") from None
    gains = resolve(scenario, model)
    noise = measurement_noise(scenario.noise, scenario.dof, scenario.n_steps, scenario.dt)
    cfg = loop_config(scenario, gains, noise)
    timings: dict = {}
    try:
        record = native.run(scenario.robot.name, cfg, scenario.q0, scenario.dq0, scenario.n_steps, timings)
    except native.SimulationError as exc:
        raise native.SimulationError(f"{scenario.path}: {exc}") from None
    return Run(scenario=scenario, gains=gains, trajectory=from_record(record, scenario.dt),
               wall_seconds=timings["loop"], outputs_seconds=timings["outputs"])
