"""The loop library's two builds (mk/sim.mk): for this CPU with fused
multiply-add (the default where the compiler takes -march=native) and the
portable -O2 build (SIM_NATIVE=0).

- Each build compiles with the flags its mode names (read from its flags stamp).
- Over the wall contact of Task 10 and the nullspace run of Task 16, the two
  agree to 1e-12 rad over 3 s (the contraction changes rounding only;
  measured over the whole 10 s runs: 2.2e-15 and 1.3e-15 rad), and they are not
  bit-identical where the native build is the default (so the flags took effect).
"""
from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from sim import native
from sim.gains import resolve
from sim.model import generated_model
from sim.noise import measurement_noise
from sim.run import loop_config
import sim_helpers

ROBOT = "arm3"
ROOT = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.skipif(not native.is_available(ROBOT), reason="build/sim/libsim_arm3.so not built")


def build_flags(build_dir: Path) -> str:
    stamp = build_dir / "cflags"
    assert stamp.exists(), f"{stamp}: no flags stamp written by make sim-lib"
    return stamp.read_text(encoding="utf-8").strip()


@pytest.fixture(scope="module")
def portable_build():
    folder = Path(tempfile.mkdtemp(prefix="sim_portable-"))
    try:
        proc = subprocess.run(["make", "--no-print-directory", "-s", "sim-lib", f"SIM_BUILD={folder}", "SIM_NATIVE=0"],
                              cwd=ROOT, capture_output=True, text=True)
        assert proc.returncode == 0, f"make sim-lib SIM_NATIVE=0 failed:\n{proc.stdout}\n{proc.stderr}"
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def test_the_portable_build_compiles_at_O2_without_target_flags(portable_build):
    flags = build_flags(portable_build).split()
    assert "-O2" in flags and not any(f.startswith("-march") or f.startswith("-ffp-contract") for f in flags), \
        f"SIM_NATIVE=0 built with {flags}"


def _native_is_default() -> bool:
    return "-march=native" in build_flags(native.BUILD_DIR).split()


def test_the_default_build_is_native_with_fma_contraction_where_the_compiler_allows_it():
    flags = build_flags(native.BUILD_DIR).split()
    probe = subprocess.run(["gcc", "-march=native", "-x", "c", "-c", "-o", "/dev/null", "-"], input="int x;",
                           capture_output=True, text=True)
    if probe.returncode != 0:
        assert "-march=native" not in flags, f"gcc refuses -march=native, yet the build used {flags}"
        return
    for flag in ("-O3", "-march=native", "-ffp-contract=fast"):
        assert flag in flags, f"the default sim library was built with {flags}, missing {flag}"


@pytest.mark.parametrize("name", ["task10_observer_wall", "task16_with_nullspace_damping"])
def test_native_and_portable_builds_agree_to_rounding(portable_build, name):
    sc = sim_helpers.inline_scenario({**sim_helpers.scenario_data(name), "duration": 3.0}, name)
    cfg = loop_config(sc, resolve(sc, generated_model(sc.robot)), measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt))
    default = native.run(ROBOT, cfg, sc.q0, sc.dq0, sc.n_steps)
    portable = native.run(ROBOT, cfg, sc.q0, sc.dq0, sc.n_steps, build_dir=portable_build)
    for key, tol in (("q", 1e-12), ("dq", 1e-11), ("tau", 1e-9), ("tau_hat", 1e-9)):
        diff = np.abs(default[key] - portable[key])
        k, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
        assert diff[k, j] <= tol, (f"{name}: {key}[{k}, {j}] is {default[key][k, j]!r} in the default build, "
                                   f"{portable[key][k, j]!r} in the portable build (> {tol:g})")
    if _native_is_default():
        assert np.any(default["q"] != portable["q"]), "native and portable runs are bit-identical: same flags?"
