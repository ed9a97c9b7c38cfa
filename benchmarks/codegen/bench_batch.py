"""Batched Python throughput: mass_matrix + gravity_torque for B states.

C bindings (one C call per batch, generated/python/arm3_c.py on
build/c/libarm3.so) and the numpy module, against a Python loop over
Pinocchio's Python bindings (pin.crba + pin.computeGeneralizedGravity per
state) on the same arm. Prints states per second (median of repeats) and
the ratios; results are compared first.

    .venv/bin/python benchmarks/codegen/bench_batch.py [B] [repeats]
"""
from __future__ import annotations

import importlib.util
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]


def load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def planar_model(p) -> pin.Model:
    """The same arm as the generated code: revolute z joints along x, rods' inertia about z."""
    model = pin.Model()
    parent = 0
    for i in range(len(p.length)):
        offset = 0.0 if i == 0 else p.length[i - 1]
        parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([offset, 0, 0])), f"joint{i + 1}")
        inertia = pin.Inertia(p.mass[i], np.array([p.com[i], 0, 0]), np.eye(3) * p.inertia[i])
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    model.gravity.linear = np.array([0, -p.gravity, 0])
    return model


def best_rate(f, count, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return count / statistics.median(times)


def main(batch: int = 20000, repeats: int = 7) -> None:
    numpy_mod = load(ROOT / "generated" / "python" / "arm3.py", "arm3_numpy")
    bindings = load(ROOT / "generated" / "python" / "arm3_c.py", "arm3_bindings")
    lib = bindings.load()
    model = planar_model(numpy_mod.DEFAULT_PARAMS)
    data = model.createData()
    q = np.random.default_rng(20240613).uniform(-np.pi, np.pi, (batch, 3))

    m_c, g_c = lib.mass_matrix(q), lib.gravity_torque(q)
    worst = 0.0
    for i in range(0, batch, max(batch // 200, 1)):
        m_pin = pin.crba(model, data, q[i]).copy()
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        worst = max(worst, np.max(np.abs(m_pin - m_c[i])),
                    np.max(np.abs(pin.computeGeneralizedGravity(model, data, q[i]) - g_c[i])))
    print(f"same arm: max |bindings - pinocchio| on 200 states = {worst:.3g}")

    def c_batch():
        lib.mass_matrix(q)
        lib.gravity_torque(q)

    def numpy_batch():
        numpy_mod.mass_matrix(q)
        numpy_mod.gravity_torque(q)

    def pin_loop():
        for qi in q:
            pin.crba(model, data, qi)
            pin.computeGeneralizedGravity(model, data, qi)

    rate_c = best_rate(c_batch, batch, repeats)
    rate_np = best_rate(numpy_batch, batch, repeats)
    rate_pin = best_rate(pin_loop, batch, max(repeats // 2, 3))
    print(f"mass_matrix + gravity_torque, B = {batch} states (median of {repeats} repeats):")
    print(f"  C bindings, one call per batch   {rate_c:14,.0f} states/s")
    print(f"  numpy module                     {rate_np:14,.0f} states/s")
    print(f"  Python loop over pin bindings    {rate_pin:14,.0f} states/s")
    print(f"  C bindings / pinocchio loop: {rate_c / rate_pin:.0f}x; numpy / pinocchio loop: {rate_np / rate_pin:.0f}x")


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:3]]
    main(*args)
