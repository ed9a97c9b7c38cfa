"""A spatial arm's bindings library as `python -m derive.bindings` builds it (derive/bindings.py), on the
session's mixed4 chain (tests/spatial_helpers.Bank: four joints, one of them prismatic, fixed joints merged).

- With GCC on x86-64 glibc it is the SIMD unity build, and the batch loops of the chain's larger
  functions (forward dynamics, the model terms, the observer step and the rest of LARGE) are vectorised:
  they call libmvec's vector sin/cos. At GCC's inlining limit of 1,000 insns they were one call of the
  per-state function per state (the Panda's inverse dynamics: 435 ns per state; inlined: 90).
- Every batch function gives what the portable build's per-state functions give (the bank's c_double
  build, strict flags at -O2), at seeded and hostile inputs across two chunks and a partial one (the
  revolute joints' angles at 1e30, one NaN or Inf entry rotating over every input entry): non-finite
  entries at the same places, finite outputs wherever the inputs are finite, finite entries within
  1e-12 normwise (1e-10 where TOLERANCE says why). Non-finite values may differ in kind: with the prismatic joint at +-Inf, an Inf times
  a term that libm's sines make exactly 0 and libmvec's (<= 4 ulp) a few 1e-16 is NaN in one build and
  +-Inf in the other.
"""

from __future__ import annotations

import re
from pathlib import Path

import codegen_helpers as h
import numpy as np
import pytest
from spatial_helpers import CLibrary

from derive.spatial.chain import PRISMATIC

KEY = "mixed4"
# Functions of mixed4 whose per-state body is above 1,000 insns and has no branch: vectorised only when
# the inlining limit lets them inline into their batch loop.
LARGE = ("forward_dynamics", "mass_coriolis_gravity", "model_terms", "nullspace_projector", "observer_step")
# Normwise relative tolerance; the dynamically consistent projector (and the damping law built on it)
# inverts J M^-1 J^T + lam^2 I, which for mixed4's 6 x 4 J has rank 4 of 6 before the damping: its
# conditioning amplifies libmvec's few ulps of sin/cos (measured 3.0e-12 and 7.8e-12; every other
# function of mixed4 <= 1.7e-13).
TOLERANCE = {"nullspace_projector": 1e-10, "nullspace_damping": 1e-10}


@pytest.fixture(scope="module")
def libraries(spatial_bank):
    """(the arm, the bindings library as python -m derive.bindings builds it, the portable build); the bank
    compiles the library with the arm (spatial_helpers.BINDINGS_ARMS)."""
    arm = spatial_bank.arm(KEY)
    if not h.bindings_recipe(arm.folder, arm.name).simd:
        pytest.skip("python -m derive.bindings builds the portable library here (not GCC on x86-64 glibc)")
    built = arm.build("bindings")
    assert built["ok"], f"the bindings library of {KEY} failed to build:\n{built['log'][-3000:]}"
    lib = Path(built["path"])
    return arm, lib, CLibrary(arm.folder, arm.manifest, lib, "double", False), arm.target("c_double")


def _inputs(spec: dict, revolute: np.ndarray, count: int, seed: int) -> dict[str, np.ndarray]:
    """Seeded inputs by argument name (codegen_helpers.RANGES), made hostile by codegen_helpers.poison_states."""
    rng = np.random.default_rng(seed)
    out = {a["name"]: rng.uniform(*h.RANGES.get(a["name"], (-1.0, 1.0)), (count, *a["shape"])) for a in spec["inputs"]}
    return h.poison_states(out, [(a["name"], max(int(np.prod(a["shape"])), 1)) for a in spec["inputs"]], revolute, seed)


@pytest.mark.parametrize("key", [KEY])
@pytest.mark.parametrize("name", LARGE)
def test_large_spatial_batch_loops_call_vector_sin_cos(libraries, key, name):
    arm, lib, _, _ = libraries
    text = h.run(["objdump", "-d", "--no-show-raw-insn", lib]).stdout
    m = re.search(rf"^[0-9a-f]+ <{arm.name}_{name}_batch>:\n(.*?)(?=\n\n|\Z)", text, re.S | re.M)
    assert m is not None, f"{arm.name}_{name}_batch not found in {lib}"
    calls = sorted(set(re.findall(r"call\s+[0-9a-f]+ <([^>]+)>", m.group(1))))
    assert any(re.fullmatch(r"_ZGV\w+_(sin|cos)@plt", c) for c in calls), (
        f"{arm.name}_{name}_batch calls no libmvec sin/cos: the per-state function did not inline into the "
        f"batch loop (derive/bindings.py's inlining limit); its calls: {calls}"
    )


@pytest.mark.parametrize("key", [KEY])
def test_spatial_bindings_batch_equals_portable_per_state_calls_on_hostile_inputs(libraries, key):
    arm, lib, simd, portable = libraries
    count = 2 * h.batch_chunk(arm.folder / "c" / f"{arm.name}_batch.c", arm.name) + 44
    revolute = np.array([j.kind != PRISMATIC for j in arm.chain.joints])
    assert not revolute.all(), "mixed4 has a prismatic joint: the hostile inputs' Inf reaches it"
    failures = []
    for spec in arm.manifest["functions"]:
        name = spec["name"]
        inputs = _inputs(spec, revolute, count, h.seed_of(name))
        finite_in = h.finite_states(inputs)
        args = [inputs[a["name"]] for a in spec["inputs"]]
        got, expected = simd.call(name, *args), portable.call(name, *args)
        got, expected = (got, expected) if isinstance(got, tuple) else ((got,), (expected,))
        for a, g, e in zip(spec["outputs"], got, expected):
            g, e = g.reshape(count, -1), e.reshape(count, -1)
            nonfinite = ~np.isfinite(g) | ~np.isfinite(e)
            differ = np.flatnonzero(np.any(np.isfinite(g) != np.isfinite(e), axis=1))
            if differ.size:
                i = int(differ[0])
                failures.append(
                    f"{name}.{a['name']}: finite in one build only in {differ.size} states; state {i}: "
                    f"batch {g[i].tolist()}, per state {e[i].tolist()}"
                )
            leaked = np.flatnonzero(finite_in & np.any(~np.isfinite(g), axis=1))
            if leaked.size:
                failures.append(f"{name}.{a['name']}: finite inputs, non-finite output in states {leaked[:5]}")
            scale = np.max(np.where(np.isfinite(e), np.abs(e), 0.0), axis=1)
            diff = np.max(np.abs(np.where(nonfinite, 0.0, g) - np.where(nonfinite, 0.0, e)), axis=1)
            err = diff / np.where(scale > 0, scale, 1.0)
            if np.max(err) > TOLERANCE.get(name, h.RTOL_DOUBLE):
                i = int(np.argmax(err))
                failures.append(f"{name}.{a['name']}: {err[i]:.3g} normwise relative at state {i}")
    assert not failures, f"{lib} against the portable build: " + "; ".join(failures)
