"""Batched Python throughput: mass_matrix + gravity_torque for B states.

C bindings (one C call per batch, generated/python/arm3_c.py on
generated/python/libarm3.so, or the library given with --library) and the numpy
module, against a Python loop over Pinocchio's Python bindings (pin.crba +
pin.computeGeneralizedGravity per state) on the same arm. Results are
compared first. The three are timed in turn within each repeat, so a burst
of load on this shared machine hits all of them; printed: median states per
second of each, and the median (min-max) of the per-repeat ratios.

    .venv/bin/python benchmarks/codegen/bench_batch.py [B] [repeats] [--library PATH]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from armgen.modules import import_generated  # noqa: E402

STEADY_CALLS = 3


def planar_model(p) -> pin.Model:
    """The same arm as the generated code: revolute z joints along x, rods' inertia about z."""
    model = pin.Model()
    parent = 0
    for i in range(len(p.length)):
        offset = 0.0 if i == 0 else p.length[i - 1]
        parent = model.addJoint(
            parent, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([offset, 0, 0])), f"joint{i + 1}"
        )
        inertia = pin.Inertia(p.mass[i], np.array([p.com[i], 0, 0]), np.eye(3) * p.inertia[i])
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    model.gravity.linear = np.array([0, -p.gravity, 0])
    return model


def timed(f) -> float:
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def simd_build(path: Path) -> bool:
    """Whether the library calls libmvec's vector sin/cos (the SIMD batch build)."""
    return b"_ZGV" in path.read_bytes()


def main(batch: int = 20000, repeats: int = 7, library: Path | None = None) -> None:
    numpy_mod = import_generated(ROOT / "generated" / "python" / "arm3.py", "arm3_numpy")
    bindings = import_generated(ROOT / "generated" / "python" / "arm3_c.py", "arm3_bindings")
    library = Path(library) if library is not None else bindings.DEFAULT_LIBRARY
    lib = bindings.load(library)
    model = planar_model(numpy_mod.DEFAULT_PARAMS)
    data = model.createData()
    q = np.random.default_rng(20240613).uniform(-np.pi, np.pi, (batch, 3))

    m_c, g_c = lib.mass_matrix(q), lib.gravity_torque(q)
    worst = 0.0
    for i in range(0, batch, max(batch // 200, 1)):
        m_pin = pin.crba(model, data, q[i]).copy()
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        worst = max(
            worst,
            np.max(np.abs(m_pin - m_c[i])),
            np.max(np.abs(pin.computeGeneralizedGravity(model, data, q[i]) - g_c[i])),
        )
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

    c_batch(), numpy_batch()  # warm up (code, caches)
    times = {key: [] for key in ("pin", "c first", "c", "numpy first", "numpy")}
    for _ in range(repeats):
        times["pin"].append(timed(pin_loop))
        for name, f in (("c", c_batch), ("numpy", numpy_batch)):
            times[f"{name} first"].append(timed(f))
            times[name].append(statistics.median(timed(f) for _ in range(STEADY_CALLS)))
    rate = {k: batch / statistics.median(v) for k, v in times.items()}

    def ratio(key):
        r = [p / t for p, t in zip(times["pin"], times[key])]
        return f"{statistics.median(r):.1f}x (per repeat {min(r):.1f}-{max(r):.1f}x)"

    kind = "SIMD build, libmvec sin/cos" if simd_build(library) else "portable build"
    print(
        f"mass_matrix + gravity_torque, B = {batch} states, {repeats} interleaved repeats; "
        f"bindings library {library} ({kind})"
    )
    print(
        f"  states/s (median over repeats); 'steady': median of {STEADY_CALLS} back-to-back calls, 'first': the call"
        f" right after other work (its fresh output pages are faulted in)"
    )
    print(f"  C bindings, one call per batch   {rate['c']:14,.0f} steady  {rate['c first']:14,.0f} first")
    print(f"  numpy module                     {rate['numpy']:14,.0f} steady  {rate['numpy first']:14,.0f} first")
    print(f"  Python loop over pin bindings    {rate['pin']:14,.0f}")
    print(f"  C bindings / pinocchio loop: steady {ratio('c')}; first {ratio('c first')}")
    print(f"  numpy / pinocchio loop:      steady {ratio('numpy')}; first {ratio('numpy first')}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("batch", nargs="?", type=int, default=20000)
    parser.add_argument("repeats", nargs="?", type=int, default=7)
    parser.add_argument("--library", type=Path, help="a bindings library other than generated/python/libarm3.so")
    args = parser.parse_args()
    main(args.batch, args.repeats, args.library)
