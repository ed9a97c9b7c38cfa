"""Closed-loop RK4 step in C (plant + controller + observer) against MuJoCo's
RK4 mj_step on the same arm, both stepping without Python in the loop.

    .venv/bin/python benchmarks/sim/bench_step.py [--steps N] [--repeats R]

Ours: one sim_run call over the Task 10 wall scenario (cartesian_impedance +
observer + wall) and over the heaviest law (complete_control, Task 16), per
step including the recording of every output. MuJoCo: mujoco.rollout over
the MJCF of the same robot file (sim/mujoco_model.py), RK4, same dt and
joint damping, passive (no controller, no observer). Prints medians and the
ratio; asserts nothing.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402
from mujoco import rollout  # noqa: E402

from sim.mujoco_model import mjcf  # noqa: E402
from sim.run import simulate  # noqa: E402
from sim.scenario import load_scenario, parse_scenario  # noqa: E402

import yaml  # noqa: E402


def ours(name: str, steps: int, repeats: int) -> list[float]:
    path = ROOT / "sim" / "scenarios" / f"{name}.yaml"
    data = yaml.safe_load(path.read_text())
    data["duration"] = steps * data.get("dt", 1e-3)
    sc = parse_scenario(data, path)
    return [simulate(sc).wall_seconds / steps for _ in range(repeats)]


def mujoco_rollout(steps: int, repeats: int) -> list[float]:
    sc = load_scenario(ROOT / "sim" / "scenarios" / "task02_free_fall.yaml")
    model = mujoco.MjModel.from_xml_string(mjcf(sc.robot, sc.joint_damping, sc.dt))
    data = mujoco.MjData(model)
    data.qpos[:] = sc.q0
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        rollout.rollout(model, data, state0[None, :], nstep=steps)
        out.append((time.perf_counter() - t0) / steps)
    return out


def mujoco_python_loop(steps: int) -> float:
    sc = load_scenario(ROOT / "sim" / "scenarios" / "task02_free_fall.yaml")
    model = mujoco.MjModel.from_xml_string(mjcf(sc.robot, sc.joint_damping, sc.dt))
    data = mujoco.MjData(model)
    data.qpos[:] = sc.q0
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - t0) / steps


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = {
        "C loop, cartesian_impedance + observer + wall (Task 10)": ours("task10_observer_wall", args.steps, args.repeats),
        "C loop, complete_control (Task 16)": ours("task16_with_nullspace_damping", args.steps, args.repeats),
        "MuJoCo rollout, RK4 mj_step (passive arm)": mujoco_rollout(args.steps, args.repeats),
    }
    print(f"{args.steps} steps, median of {args.repeats} runs (per step):")
    for label, times in rows.items():
        print(f"  {label:<58s} {statistics.median(times) * 1e9:9.0f} ns  (min {min(times) * 1e9:.0f})")
    print(f"  {'MuJoCo mj_step from a Python loop (for reference)':<58s} "
          f"{mujoco_python_loop(min(args.steps, 20_000)) * 1e9:9.0f} ns")
    mj = statistics.median(rows["MuJoCo rollout, RK4 mj_step (passive arm)"])
    for label in list(rows)[:2]:
        print(f"ratio MuJoCo / ours [{label}]: {mj / statistics.median(rows[label]):.1f}x (target >= 20x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
