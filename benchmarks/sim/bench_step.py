"""Closed-loop RK4 step in C (plant + controller + observer) against MuJoCo's
RK4 mj_step on the same arm, both stepping without Python in the loop.

    .venv/bin/python benchmarks/sim/bench_step.py [--steps N] [--repeats R]

Ours: one sim_run call (sim/csrc) per repeat: per step the generated
controller and observer once, the generated forward dynamics four times
(RK4) plus the plant's friction (and the wall, in the second row), all
through the *_sc entry points: libm sincos of the three joints every 8
steps, Taylor-shifted to the RK4 stage angles and the steps in between, and
the folded build (the robot file's parameters compiled in). MuJoCo:
mujoco.rollout over the MJCF of the same robot file (tests/mujoco_oracle.py),
RK4, same dt and joint damping, passive (no controller, no observer).
Both write their states into arrays touched beforehand, so first-touch page
faults are in neither number. Prints medians and ratios; asserts nothing.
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
sys.path.insert(0, str(ROOT / "tests"))  # the MuJoCo oracle lives with the tests

import mujoco  # noqa: E402
import yaml  # noqa: E402
from mujoco import rollout  # noqa: E402
from mujoco_oracle import mjcf  # noqa: E402

from sim import native  # noqa: E402
from sim.gains import resolve  # noqa: E402
from sim.model import generated_model  # noqa: E402
from sim.noise import measurement_noise  # noqa: E402
from sim.run import loop_config  # noqa: E402
from sim.scenario import parse_scenario  # noqa: E402

CASES = {
    "impedance + observer (Task 10, no wall)": "task10_observer_no_wall",
    "impedance + observer + wall contact (Task 10)": "task10_observer_wall",
    "complete_control, no observer (Task 16)": "task16_with_nullspace_damping",
    "operational_space_control, no observer (Task 16)": "task16_operational_space_damped",
}


def _scenario(name: str, steps: int):
    path = ROOT / "sim" / "scenarios" / f"{name}.yaml"
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["duration"] = steps * data.get("dt", 1e-3)
    return parse_scenario(data, path)


def ours(name: str, steps: int, repeats: int) -> list[float]:
    sc = _scenario(name, steps)
    gains = resolve(sc, generated_model(sc.robot))
    cfg = loop_config(sc, gains, measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt))
    record = native.allocate_record(sc.dof, sc.n_steps)
    for arr in record.values():
        arr.fill(0.0)
    out = []
    for _ in range(repeats):
        timings: dict = {}
        native.run(sc.robot.name, cfg, sc.q0, sc.dq0, sc.n_steps, timings, record)
        out.append(timings["loop"] / steps)
    return out


def _mujoco(steps: int):
    sc = _scenario("task10_observer_no_wall", steps)
    model = mujoco.MjModel.from_xml_string(mjcf(sc.robot, sc.joint_damping, sc.dt))
    data = mujoco.MjData(model)
    data.qpos[:] = sc.q0
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    return model, data, state0


def mujoco_rollout(steps: int, repeats: int) -> list[float]:
    model, data, state0 = _mujoco(steps)
    states = np.zeros((1, steps, state0.size))
    sensors = np.zeros((1, steps, max(model.nsensordata, 1)))[:, :, : model.nsensordata]
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        rollout.rollout(model, data, state0[None, :], nstep=steps, state=states, sensordata=sensors)
        out.append((time.perf_counter() - t0) / steps)
    return out


def mujoco_python_loop(steps: int) -> float:
    model, data, state0 = _mujoco(steps)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - t0) / steps


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    rows = {label: ours(name, args.steps, args.repeats) for label, name in CASES.items()}
    mj = mujoco_rollout(args.steps, args.repeats)
    print(f"{args.steps} steps of 1 ms, median of {args.repeats} runs, per step:")
    for label, times in rows.items():
        print(f"  C loop, {label:<48s} {statistics.median(times) * 1e9:8.0f} ns  (min {min(times) * 1e9:.0f})")
    print(
        f"  {'MuJoCo rollout, RK4 mj_step (passive arm)':<56s} {statistics.median(mj) * 1e9:8.0f} ns  "
        f"(min {min(mj) * 1e9:.0f})"
    )
    print(
        f"  {'MuJoCo mj_step from a Python loop (reference only)':<56s} "
        f"{mujoco_python_loop(min(args.steps, 20_000)) * 1e9:8.0f} ns"
    )
    for label, times in rows.items():
        print(
            f"ratio MuJoCo / C loop [{label}]: {statistics.median(mj) / statistics.median(times):.1f}x (target >= 20x)"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
