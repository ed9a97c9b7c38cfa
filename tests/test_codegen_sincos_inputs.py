"""The generated <name>_sc entry points (joint sines and cosines as inputs):

- each equals the derivation's SymPy expression at the 200 seeded states of
  test_codegen_equality (30-digit oracle; double with parameters from the
  struct and folded, float with parameters), given sin/cos of q from libm;
- each equals its q-variant at 200 seeded states of which some have huge
  angles (1e3 .. 1e9 rad) or NaN/Inf in q or dq: the same NaN pattern (NaN
  in -> NaN out wherever an output depends on that input; M does not depend
  on q1, so observer_init stays finite for a NaN q1 in both), no non-finite
  output from finite inputs, and agreement to 1e-12 normwise, relaxed at
  huge angles by the rounding of the q-variant's angle sums (q1 + q2 loses
  |q| 2^-53);
- their bodies call no sin/cos: the joint trig comes from the arguments only.
"""

from __future__ import annotations

import math
import re

import codegen_helpers as h
import numpy as np
import pytest

from derive.codegen.sincos_inputs import sincos_functions

ROBOT = "arm3"
C_DIR = h.GENERATED / "c"
PAIRS = sincos_functions(h.module_spec(h.ARM3))
NAMES = [fn.name for fn, _ in PAIRS]
VARIANT = {fn.name: variant for fn, variant in PAIRS}
ORIGINAL = {fn.name: fn for fn, _ in PAIRS}
BUILD_CASES = {"c_double": ("double", False), "c_double_folded": ("double", True), "c_float": ("float", False)}
HUGE = (1e3, 1e6, 1e9)
RTOL_Q_VARIANT = 1e-12


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    out = tmp_path_factory.mktemp("sincos_builds")
    module = h.module_spec(h.ARM3)
    jobs, libs = [], {}
    for target, (real, fold) in BUILD_CASES.items():
        lib = out / f"lib{ROBOT}_{target}.so"
        jobs.append(h.shared_library_job([C_DIR / f"{ROBOT}.c"], lib, ROBOT, real, fold))
        libs[target] = lib
    h.compile_all(jobs)
    return Builds({t: h.load_build(module, C_DIR, libs[t], *BUILD_CASES[t]) for t in BUILD_CASES})


class Builds(dict):
    """The loaded builds; a short repr, because a failure's traceback prints
    fixture values and a CBuild's repr would print every SymPy expression."""

    def __repr__(self) -> str:
        return f"Builds({', '.join(self)})"


def with_joint_trig(inputs: dict, real: str) -> dict:
    """inputs plus sin_q, cos_q from libm (math.sin is the C library's; NaN for NaN/Inf as in C),
    rounded as the build sees them."""
    q = inputs["q"]
    dtype = np.float32 if real == "float" else np.float64
    out = dict(inputs)
    for key, f in (("sin_q", math.sin), ("cos_q", math.cos)):
        values = np.vectorize(lambda x: f(x) if math.isfinite(x) else math.nan)(q)
        out[key] = values.astype(dtype).astype(np.float64)
    return out


def test_every_function_the_sim_loop_calls_has_a_sincos_variant():
    """The loop (sim/csrc/sim_loop.c) calls the _sc entries it names (plant, observer) and every controller
    of the manifest's table (through its X-macro): each has a _sc variant in the generated C and in the
    manifest; fails naming a function the loop would call without one."""
    loop = (h.ROOT / "sim" / "csrc" / "sim_loop.c").read_text(encoding="utf-8")
    named = set(re.findall(r"\bX\((\w+)_sc\)", loop)) | set(re.findall(r"->(\w+)_sc\(", loop))
    assert {"fk_jacobian", "forward_dynamics", "observer_init", "observer_step"} <= named, (
        f"sim_loop.c: the plant's and observer's _sc calls not found (found {sorted(named)})"
    )
    assert "API(CONTROLLERS)" in loop, "sim_loop.c no longer takes its controllers from the manifest's table"
    api = h.api_manifest(h.GENERATED, ROBOT)
    expected = named | {c["function"] for c in api["controllers"][1:]}
    in_manifest = {f["name"] for f in api["functions"] if f["sincos"]}
    missing = expected - (set(NAMES) & in_manifest)
    assert not missing, f"no _sc variant for {sorted(missing)}"


@pytest.mark.parametrize("target", BUILD_CASES)
@pytest.mark.parametrize("name", NAMES)
def test_sincos_variant_equals_sympy_expression_at_200_states(builds, target, name):
    real, fold = BUILD_CASES[target]
    fn, inputs, params, expected = h.reference(h.ARM3, name, fold)
    variant = VARIANT[name]
    got = builds[target].call(variant, with_joint_trig(inputs, real), params)
    h.assert_matches(target, variant, got, expected, inputs, h.RTOL_FLOAT if real == "float" else h.RTOL_DOUBLE, real)


def hostile_inputs(fn, seed: int) -> tuple[dict, np.ndarray]:
    """200 seeded states: regular and singular ones, 30 at huge angles, 10
    with NaN or Inf in q and 5 with NaN in dq (when fn takes dq)."""
    inputs = h.sample_inputs(fn, 3, seed)
    rng = np.random.default_rng(seed + 1)
    q = inputs["q"]
    huge = np.zeros(q.shape[0])
    for i in range(30):
        scale = HUGE[i % len(HUGE)]
        q[100 + i] = rng.uniform(-scale, scale, q.shape[1])
        huge[100 + i] = np.sum(np.abs(q[100 + i]))
    for i in range(10):
        q[140 + i, i % 3] = [np.nan, np.inf, -np.inf][i % 3]
    if "dq" in inputs:
        for i in range(5):
            inputs["dq"][160 + i, i % 3] = np.nan
    return inputs, huge


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
@pytest.mark.parametrize("name", NAMES)
def test_sincos_variant_equals_q_variant_including_huge_angles_and_nan(builds, name, fold):
    build = builds["c_double_folded" if fold else "c_double"]
    fn, variant = ORIGINAL[name], VARIANT[name]
    inputs, angle_sum = hostile_inputs(fn, h.seed_of(name) + 7)
    params = None if fold else h.perturbed_params(h.module_spec(h.ARM3), h.PARAM_SEED)
    expected = build.call(fn, inputs, params)
    got = build.call(variant, with_joint_trig(inputs, "double"), params)
    nonfinite_in = ~np.all(np.isfinite(inputs["q"]), axis=1)
    if "dq" in inputs:
        nonfinite_in |= ~np.all(np.isfinite(inputs["dq"]), axis=1)
    for arg, e, g in zip(fn.outputs, expected, got):
        e, g = e.reshape(e.shape[0], -1), g.reshape(g.shape[0], -1)
        nan_e, nan_g = np.isnan(e), np.isnan(g)
        if np.any(nan_e != nan_g):
            i, j = np.argwhere(nan_e != nan_g)[0]
            raise AssertionError(
                f"{variant.name} output {arg.name}[{j}] ({arg.labels[j]}) at state {i}: "
                f"q-variant gives {e[i, j]!r}, _sc gives {g[i, j]!r} "
                f"(q = {inputs['q'][i].tolist()})"
            )
        unexpected = np.flatnonzero(np.any(~np.isfinite(g), axis=1) & ~nonfinite_in)
        assert unexpected.size == 0, (
            f"{variant.name} output {arg.name}: finite inputs gave a non-finite output at state {unexpected[0]} "
            f"(q = {inputs['q'][unexpected[0]].tolist()})"
        )
        finite = ~nonfinite_in
        norms = np.max(np.abs(e[finite]), axis=1)
        diff = np.max(np.abs(g[finite] - e[finite]), axis=1)
        # The q-variant rounds angle sums (q1 + q2 + q3) before its libm call; the
        # _sc body never forms them. Allow that rounding, amplified at most 1e4-fold.
        allowed = (RTOL_Q_VARIANT + 1e4 * 2.0**-53 * angle_sum[finite]) * np.maximum(norms, 1.0)
        bad = np.flatnonzero(diff > allowed)
        if bad.size:
            k = int(bad[np.argmax(diff[bad] / allowed[bad])])
            i = int(np.flatnonzero(finite)[k])
            j = int(np.argmax(np.abs(g[i] - e[i])))
            raise AssertionError(
                f"{variant.name} output {arg.name}[{j}] ({arg.labels[j]}) differs from {fn.name} "
                f"in {bad.size} of {int(finite.sum())} finite states; worst state {i}: "
                f"q-variant {e[i, j]!r}, _sc {g[i, j]!r} (allowed {allowed[k]:.3g}; "
                f"q = {inputs['q'][i].tolist()})"
            )


def test_sincos_variant_bodies_call_no_trig():
    text = (C_DIR / f"{ROBOT}.c").read_text(encoding="utf-8")
    for name in NAMES:
        body = re.search(rf"\nvoid {ROBOT}_{name}_sc\(.*?\n}}\n", text, flags=re.S)
        assert body, f"{ROBOT}_{name}_sc not found in {ROBOT}.c"
        calls = re.findall(r"ARM3_(?:SIN|COS)\(", body.group(0))
        assert not calls, f"{ROBOT}_{name}_sc still calls sin/cos {len(calls)} times"
        header = (C_DIR / f"{ROBOT}.h").read_text(encoding="utf-8")
        comment = re.search(rf"\* {ROBOT}_{name}_sc: ((?!\*/).)*", header, flags=re.S)
        assert comment and "trig: no libm call" in comment.group(0), (
            f"{ROBOT}.h: the comment of {ROBOT}_{name}_sc does not say it makes no libm call"
        )
