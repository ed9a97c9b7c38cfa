"""The loop library's two builds (sim/build.py): for this CPU with fused
multiply-add (the default where the compiler takes -march=native) and the
portable -O2 build (native=False, SIM_NATIVE=0).

- Each build compiles with the flags its mode names (read from the build.json
  the builder wrote beside the library, with the commands it ran).
- Over the wall contact of Task 10 and the nullspace run of Task 16, the two
  agree to 1e-12 rad over 3 s (the contraction changes rounding only;
  measured over the whole 10 s runs: 2.2e-15 and 1.3e-15 rad), and they are not
  bit-identical where the native build is the default (so the flags took effect).
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import sim_helpers

from sim import build, native
from sim.gains import resolve
from sim.model import generated_model
from sim.noise import measurement_noise
from sim.run import loop_config

ROBOT = "arm3"

pytestmark = pytest.mark.skipif(not native.is_available(ROBOT), reason="generated/ holds no arm3 or no compiler")


def build_flags(loop: native.NativeLoop) -> list[str]:
    record = build.build_record(loop.path)
    assert tuple(record["flags"]) == loop.flags, f"{loop.path}: build.json says {record['flags']}, loaded {loop.flags}"
    compile_loop = next(cmd for cmd in record["commands"] if cmd[-1].endswith("sim_loop.o"))
    assert all(f in compile_loop for f in record["flags"]) and "-Werror" in compile_loop, compile_loop
    return record["flags"]


@pytest.fixture(scope="module")
def portable_build():
    return native.load(ROBOT, native=False)


def test_the_portable_build_compiles_at_O2_without_target_flags(portable_build):
    flags = build_flags(portable_build)
    assert "-O2" in flags and not any(f.startswith("-march") or f.startswith("-ffp-contract") for f in flags), (
        f"SIM_NATIVE=0 built with {flags}"
    )


def _native_is_default() -> bool:
    return "-march=native" in build_flags(native.load(ROBOT))


def test_the_default_build_is_native_with_fma_contraction_where_the_compiler_allows_it(monkeypatch):
    monkeypatch.delenv("SIM_NATIVE", raising=False)
    flags = build_flags(native.load(ROBOT))
    probe = subprocess.run(
        ["gcc", "-march=native", "-x", "c", "-c", "-o", "/dev/null", "-"],
        input="int x;",
        capture_output=True,
        text=True,
    )
    if probe.returncode != 0:
        assert "-march=native" not in flags, f"gcc refuses -march=native, yet the build used {flags}"
        return
    for flag in ("-O3", "-march=native", "-ffp-contract=fast"):
        assert flag in flags, f"the default sim library was built with {flags}, missing {flag}"


@pytest.mark.parametrize("name", ["task10_observer_wall", "task16_with_nullspace_damping"])
def test_native_and_portable_builds_agree_to_rounding(portable_build, name):
    sc = sim_helpers.inline_scenario({**sim_helpers.scenario_data(name), "duration": 3.0}, name)
    cfg = loop_config(
        sc, resolve(sc, generated_model(sc.robot)), measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt)
    )
    default = native.run(ROBOT, cfg, sc.q0, sc.dq0, sc.n_steps)
    portable = native.run(portable_build, cfg, sc.q0, sc.dq0, sc.n_steps)
    for key, tol in (("q", 1e-12), ("dq", 1e-11), ("tau", 1e-9), ("tau_hat", 1e-9)):
        diff = np.abs(default[key] - portable[key])
        k, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
        assert diff[k, j] <= tol, (
            f"{name}: {key}[{k}, {j}] is {default[key][k, j]!r} in the default build, "
            f"{portable[key][k, j]!r} in the portable build (> {tol:g})"
        )
    if _native_is_default():
        assert np.any(default["q"] != portable["q"]), "native and portable runs are bit-identical: same flags?"
