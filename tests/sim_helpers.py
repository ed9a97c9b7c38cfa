"""Helpers shared by the simulator tests: cached runs, inline scenarios, and
the independent oracles (SymPy energies, a MuJoCo model of the arm, scipy's
solve_ivp at tight tolerance).

Runs are cached per (scenario, overrides), so a session simulates each
configuration once however many tests look at it.
"""

from __future__ import annotations

import copy
import json
from functools import cache
from pathlib import Path

import numpy as np
import sympy as sp
import yaml

from armgen.modules import import_generated
from derive import derive_model
from sim.run import simulate
from sim.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "sim" / "scenarios"
ARM3 = ROOT / "robots" / "planar3.yaml"


@cache
def numpy_module():
    """The generated numpy module generated/python/arm3.py: a code path separate from the C the loop runs."""
    return import_generated(ROOT / "generated" / "python" / "arm3.py", "generated_arm3_numpy")


@cache
def scenario_data(name: str) -> dict:
    return yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text(encoding="utf-8"))


def inline_scenario(data: dict, name: str = "inline"):
    """A scenario from a dict, resolved as if it were a file in sim/scenarios (never written)."""
    return parse_scenario(copy.deepcopy(data), SCENARIOS / f"{name}.yaml")


def _merge(base: dict, overrides: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        elif value is None:
            out.pop(key, None)
        else:
            out[key] = value
    return out


@cache
def _cached_run(name: str, overrides_json: str):
    data = _merge(scenario_data(name), json.loads(overrides_json))
    return simulate(inline_scenario(data, name))


def run(name: str, **overrides):
    """Simulate scenario `name` (a file stem in sim/scenarios) with top-level
    overrides (nested dicts merge, None deletes a key); cached per session."""
    return _cached_run(name, json.dumps(overrides, sort_keys=True))


def run_inline(data: dict):
    return _cached_run_inline(json.dumps(data, sort_keys=True))


@cache
def _cached_run_inline(data_json: str):
    return simulate(inline_scenario(json.loads(data_json)))


def free_motion(q0_deg, duration: float, dt: float = 1e-3, joint_damping=None, dq0=None) -> dict:
    data = {"robot": "../../robots/planar3.yaml", "duration": duration, "dt": dt, "q0_deg": list(q0_deg)}
    if joint_damping is not None:
        data["joint_damping"] = list(joint_damping)
    if dq0 is not None:
        data["dq0"] = list(dq0)
    return data


# --- oracle: energy from the symbolic model (SymPy, not the generated C) ------


@cache
def energy_functions(n: int = 3):
    """(T(q, dq), V(q)) of the robot file arm3 as numpy functions, from derive's SymPy."""
    from derive import load_robot

    m = derive_model(n)
    values = m.params.values(load_robot(ARM3))
    q, dq = list(m.state.q), list(m.state.dq)
    kinetic = sp.lambdify([q, dq], m.numeric("kinetic_energy", values), "numpy")
    potential = sp.lambdify([q], m.numeric("potential_energy", values), "numpy")
    return kinetic, potential


# --- oracle: MuJoCo ------------------------------------------------------------


def mujoco_free_motion(robot, q0, dq0, joint_damping, duration: float, dt: float) -> np.ndarray:
    """Joint angles at t = 0, dt, ..., duration from MuJoCo's RK4 (rows x n)."""
    import mujoco
    from mujoco import rollout
    from mujoco_oracle import mjcf

    model = mujoco.MjModel.from_xml_string(mjcf(robot, joint_damping, dt))
    data = mujoco.MjData(model)
    n_steps = round(duration / dt)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data.qpos[:] = q0
    data.qvel[:] = dq0
    mujoco.mj_forward(model, data)
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    states, _ = rollout.rollout(model, data, state0[None, :], nstep=n_steps)
    # FULLPHYSICS = [time, qpos, qvel, act, ...]; rollout returns the states after each step.
    q = states[0, :, 1 : 1 + model.nq]
    return np.vstack([q0, q])


# --- oracle: scipy solve_ivp at tight tolerance --------------------------------


def reference_free_motion(model, q0, dq0, joint_damping, t_eval: np.ndarray) -> np.ndarray:
    """q at t_eval from DOP853 (rtol = atol = 1e-12) on the generated forward dynamics + friction."""
    from scipy.integrate import solve_ivp

    n = len(q0)
    damping = np.asarray(joint_damping, dtype=float)

    def rate(_t, x):
        q, dq = x[:n], x[n:]
        return np.concatenate([dq, model.forward_dynamics(q, dq, -damping * dq)])

    sol = solve_ivp(
        rate, (t_eval[0], t_eval[-1]), np.concatenate([q0, dq0]), method="DOP853", rtol=1e-12, atol=1e-12, t_eval=t_eval
    )
    assert sol.success, sol.message
    return sol.y[:n].T


def reference_zoh(model, control, q0, dq0, joint_damping, dt: float, n_steps: int) -> np.ndarray:
    """Sampled-data reference: tau = control(q_k, dq_k) held over each step, each step
    integrated by DOP853 at rtol = atol = 1e-12. Rows of [q, dq] at t_k."""
    from scipy.integrate import solve_ivp

    n = len(q0)
    damping = np.asarray(joint_damping, dtype=float)
    x = np.concatenate([q0, dq0]).astype(float)
    out = [x.copy()]
    for _ in range(n_steps):
        tau = control(x[:n], x[n:])

        def rate(_t, y, tau=tau):
            return np.concatenate([y[n:], model.forward_dynamics(y[:n], y[n:], tau - damping * y[n:])])

        sol = solve_ivp(rate, (0.0, dt), x, method="DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success, sol.message
        x = sol.y[:, -1]
        out.append(x.copy())
    return np.array(out)


def worst(name: str, got: np.ndarray, want: np.ndarray, t: np.ndarray | None = None) -> str:
    """'name[i, j] = got vs want (at t)' for the largest difference, for failure messages."""
    diff = np.abs(np.asarray(got) - np.asarray(want))
    idx = np.unravel_index(np.argmax(diff), diff.shape)
    at = f" at t = {t[idx[0]]:.4g} s" if t is not None else ""
    return (
        f"{name}{list(idx)} = {np.asarray(got)[idx]:.12g} vs {np.asarray(want)[idx]:.12g} (|diff| {diff[idx]:.3g}){at}"
    )
