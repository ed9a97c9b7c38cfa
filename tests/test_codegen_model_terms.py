"""arm3_model_terms, the one entry for the model terms a controller reads (pose, J, M, C dq, g):

- in C double (parameters from the struct, perturbed, and folded) its outputs equal those of
  arm3_fk_jacobian and arm3_mass_coriolis_gravity to 1e-12 of each output's largest entry over
  200 seeded states (some at the singular q2, q3 in {0, pi}): the same model, whatever trig form
  each is lowered in;
- its printed C body makes exactly n sin/cos argument pairs, sin and cos of each joint angle
  once (the angle sums built by angle addition), and its header says so;
- no plain function's printed body calls sin or cos of one argument twice.

Its agreement with the SymPy oracle in every target, and that of model_terms_sc, are the
parametrised tests of test_codegen_equality and test_codegen_sincos_inputs.
"""

from __future__ import annotations

import re
from collections import Counter

import codegen_helpers as h
import numpy as np
import pytest

ROBOT = "arm3"
C_DIR = h.GENERATED / "c"
MODULE = h.module_spec(h.ARM3)
FUNCTIONS = {fn.name: fn for fn in MODULE.functions}
PARTS = {"fk_jacobian": ("pose", "J"), "mass_coriolis_gravity": ("M", "c", "g")}
RTOL = 1e-12
SEED = 1313
TRIG_CALL = re.compile(rf"{ROBOT.upper()}_(SIN|COS)\(([^()]*)\)")


@pytest.fixture(scope="module")
def builds(tmp_path_factory):
    out = tmp_path_factory.mktemp("model_terms_builds")
    cases = {"params": False, "folded": True}
    libs = {case: out / f"lib{ROBOT}_{case}.so" for case in cases}
    h.compile_all([h.shared_library_job([C_DIR / f"{ROBOT}.c"], libs[c], ROBOT, "double", f) for c, f in cases.items()])
    return {case: h.load_build(MODULE, C_DIR, libs[case], "double", fold) for case, fold in cases.items()}


def bodies(name: str) -> dict[str, str]:
    """The printed C body of arm3_<name>: {"folded": ..., "params": ...} (the two #ifdef branches)."""
    text = (C_DIR / f"{ROBOT}.c").read_text(encoding="utf-8")
    match = re.search(rf"^void {ROBOT}_{name}\(.*?\)\n\{{\n(.*?)\n\}}", text, re.S | re.M)
    assert match, f"no definition of {ROBOT}_{name} in {C_DIR / f'{ROBOT}.c'}"
    folded, params = match.group(1).split("#else")
    return {"folded": folded, "params": params}


def trig_calls(body: str) -> Counter:
    """(SIN or COS, argument) -> how many times the body calls it."""
    return Counter(TRIG_CALL.findall(body))


@pytest.mark.parametrize("case", ["params", "folded"])
def test_model_terms_equal_fk_jacobian_and_mass_coriolis_gravity(builds, case):
    """Each output of model_terms equals the same-named output of fk_jacobian or
    mass_coriolis_gravity to 1e-12 of that output's largest entry over 200 seeded
    states. Fails when the combined entry computes a different quantity (an output from the
    wrong expression, a dropped or misplaced entry) or when its angle-addition trig loses accuracy."""
    build = builds[case]
    fn = FUNCTIONS["model_terms"]
    inputs = h.sample_inputs(fn, MODULE.n, SEED)
    params = None if build.fold else h.perturbed_params(MODULE, SEED)
    combined = dict(zip((a.name for a in fn.outputs), build.call(fn, inputs, params)))
    assert set(combined) == {name for names in PARTS.values() for name in names}, sorted(combined)
    for part, names in PARTS.items():
        other = FUNCTIONS[part]
        own = {a.name: inputs[a.name] for a in other.inputs}
        separate = dict(zip((a.name for a in other.outputs), build.call(other, own, params)))
        for name in names:
            count = len(inputs["q"])
            got, want = combined[name].reshape(count, -1), separate[name].reshape(count, -1)
            # c = C dq is exactly 0 at some singular states: the scale is the output's, over the sample
            err = np.max(np.abs(got - want), axis=1) / np.max(np.abs(want))
            worst = int(np.argmax(err))
            assert err[worst] <= RTOL, (
                f"{case}: model_terms {name} differs from {part} {name} by {err[worst]:.3g} of its largest entry at state "
                f"{worst}, q = {inputs['q'][worst]}: {got[worst]} vs {want[worst]}"
            )


@pytest.mark.parametrize("case", ["params", "folded"])
def test_model_terms_body_makes_one_sincos_per_joint(case):
    """The printed body of arm3_model_terms calls SIN and COS exactly once each of every joint
    angle q1..qn and of nothing else (n sincos pairs), and the header's trig line counts n
    arguments in the joint form. Fails when the lowering falls back to sin/cos of angle sums
    (arguments such as q1 + q2) or repeats a call."""
    joints = [f"q{i + 1}" for i in range(MODULE.n)]
    calls = trig_calls(bodies("model_terms")[case])
    want = Counter({(kind, q): 1 for q in joints for kind in ("SIN", "COS")})
    assert calls == want, f"{case}: trig calls {dict(calls)}, want sin and cos of {joints} once each"
    header = (C_DIR / f"{ROBOT}.h").read_text(encoding="utf-8")
    block = header.split(f" * {ROBOT}_model_terms: ", 1)[1].split("*/", 1)[0]
    trig = f"trig: {MODULE.n} sin/cos arguments (sin/cos of each joint angle, sums by angle addition)\n"
    assert trig in block, f"header of {ROBOT}_model_terms lacks {trig!r}:\n{block}"


def test_no_function_calls_sin_or_cos_of_one_argument_twice():
    """In every plain function's printed body (both #ifdef branches) each SIN(x) and each COS(x)
    appears at most once: a repeated trig term is a CSE temporary, never a second libm call.
    Fails when a lowering leaves the same trig term in two places (e.g. a rewrite after CSE)."""
    repeated = []
    for fn in MODULE.functions:
        for case, body in bodies(fn.name).items():
            repeated += [
                f"{fn.name} ({case}): {kind}({arg}) x{k}" for (kind, arg), k in trig_calls(body).items() if k > 1
            ]
    assert not repeated, "; ".join(repeated)
