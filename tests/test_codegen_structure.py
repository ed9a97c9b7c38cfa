"""The emission pipeline's own facts: the chain rewrite before CSE is an exact
identity, the op count of M + C dq + g meets the issue's target, the trig
plan reuses the sums a function needs, common factors stay exact, and CSE
temporaries are numbered in evaluation order."""

from __future__ import annotations

import re
import sys

import codegen_helpers as h
import numpy as np
import pytest
import sympy as sp

from derive.codegen.cse import CommonFactors, lower
from derive.codegen.structure import SOLVE, restructure
from derive.codegen.trig import joint_trig, plan_splits, requested_sums

OP_TARGET = 60  # issue 3: M + C dq + g of the report's arm after CSE


def _equal_at_points(a, b, seed: int, points: int = 5) -> bool:
    rng = np.random.default_rng(seed)
    symbols = sorted(sp.sympify(a).free_symbols | sp.sympify(b).free_symbols, key=lambda x: x.name)
    for _ in range(points):
        point = {
            x: sp.Float(rng.uniform(0.2, 2.0) if x.name[0] in "lmrIg" else rng.uniform(-3, 3), 40) for x in symbols
        }
        va, vb = sp.N(sp.sympify(a).xreplace(point), 40), sp.N(sp.sympify(b).xreplace(point), 40)
        if abs(va - vb) > sp.Float("1e-30") * max(1, abs(va)):
            return False
    return True


def _exactly_equal(a, b) -> bool:
    return sp.expand(sp.expand_trig(sp.expand(a - b))) == 0


@pytest.mark.parametrize("robot_file", [h.ARM3, h.ARM4], ids=["arm3", "arm4"])
def test_chain_rewrite_of_every_flagged_output_equals_the_derivation(robot_file):
    module = h.module_spec(robot_file)
    params = set(module.param_values)
    checked = 0
    for fn in module.functions:
        for arg in fn.outputs:
            if arg.structure is None:
                continue
            rewritten = restructure(
                arg.structure, tuple(sp.sympify(v) for v in arg.values), module.dq, params, arg.system
            )
            for i, (old, new) in enumerate(zip(arg.values, rewritten)):
                if arg.structure == SOLVE:  # rational in the entries: compare at seeded points, 40 digits
                    assert _equal_at_points(old, new, seed=i), f"{fn.name}.{arg.name}[{i}]: solve rewrite differs"
                else:
                    assert _exactly_equal(old, new), f"{fn.name}.{arg.name}[{i}]: rewrite {new} != derivation {old}"
                checked += 1
    assert checked >= 4 * module.n, f"only {checked} entries carry a chain rewrite"


def test_mass_coriolis_gravity_as_emitted_takes_at_most_60_ops_counted_as_printed_and_as_compiled():
    """The emitted form (per-joint sincos), folded: SymPy count_ops with each
    literal counted once, and GCC's own count of the compiled C."""
    module = h.module_spec(h.ARM3)
    fn = next(f for f in module.functions if f.name == "mass_coriolis_gravity")
    kept = lower(fn, module, fold=True)
    assert kept.trig == "joint" and kept.calls == 3, f"emitted with {kept.trig} trig, {kept.calls} sin/cos arguments"
    assert kept.printed_ops <= OP_TARGET, (
        f"M + C dq + g takes {kept.printed_ops} ops as printed (SymPy count_ops {kept.ops}), target {OP_TARGET}"
    )
    sys.path.insert(0, str(h.ROOT / "benchmarks" / "codegen"))
    from op_counts import compiled_ops

    arith, calls = compiled_ops(h.GENERATED / "c" / "arm3.c", "arm3_mass_coriolis_gravity")
    assert calls == 3 and arith + calls <= OP_TARGET, (
        f"gcc -O2 emits {arith} arithmetic operations and {calls} math calls for M + C dq + g (target {OP_TARGET})"
    )


def test_trig_plan_builds_cos_q123_from_q1_and_q2_plus_q3_when_m_needs_those():
    """cos(q1+q2+q3) = cos q1 cos(q2+q3) - sin q1 sin(q2+q3) reuses the sum M
    and C dq need; peeling off q3 would need sin(q1+q2), which nothing else uses."""
    q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)
    outputs = [(sp.cos(q2 + q3), sp.sin(q2 + q3), sp.cos(q1 + q2), sp.cos(q1 + q2 + q3))]
    split = plan_splits(requested_sums(outputs[0]))
    assert set(split[q1 + q2 + q3]) == {q1, q2 + q3}, f"split of q1+q2+q3: {split[q1 + q2 + q3]}"
    rewritten, definitions = joint_trig(outputs)
    assert len(definitions) == 6, f"{len(definitions)} placeholder definitions (3 sums x sin, cos)"
    table = dict(definitions)
    point = {q1: sp.Rational(3, 10), q2: sp.Rational(-7, 10), q3: sp.Rational(11, 10)}
    for orig, new in zip(outputs[0], rewritten[0]):
        value = new
        for _ in range(3):
            value = value.xreplace(table)
        assert abs(sp.N((value - orig).subs(point), 30)) < 1e-25, f"{new} != {orig}"


def test_common_factor_pass_keeps_the_value_and_saves_one_multiply_per_merged_term():
    a, b, c, d = sp.symbols("a b c d", real=True)
    factor = CommonFactors()
    expr = a / 6 + b / 6 - c / 6 + 3 * d
    out = factor(expr)
    assert len(factor.temps) == 1, f"temporaries {factor.temps}"
    ((t, definition),) = factor.temps
    assert sp.expand(out.xreplace({t: definition}) - expr) == 0, f"{out} with {t} = {definition} != {expr}"
    assert sp.count_ops(out) + sp.count_ops(definition) == sp.count_ops(expr) - 2, (out, definition)


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
def test_emitted_trig_form_has_the_lower_weighted_cost(fold):
    """Per function the lowering keeps the trig form with fewer ops + LIBM_CALL_COST x calls."""
    module = h.module_spec(h.ARM3)
    for fn in module.functions:
        chosen = lower(fn, module, fold=fold)
        other = lower(fn, module, fold=fold, trig="joint" if chosen.trig == "direct" else "direct")
        assert chosen.cost <= other.cost, (
            f"{fn.name}: kept {chosen.trig} ({chosen.ops} ops, {chosen.calls} calls) over {other.trig} "
            f"({other.ops} ops, {other.calls} calls)"
        )


def test_joint_trig_needs_one_sincos_per_joint_at_most():
    module = h.module_spec(h.ARM3)
    for fn in module.functions:
        low = lower(fn, module, trig="joint")
        assert low.calls <= module.n, f"{fn.name}: {low.calls} trig arguments with per-joint trig"


def test_header_states_the_op_counts_of_each_function():
    module = h.module_spec(h.ARM3)
    header = (h.GENERATED / "c" / "arm3.h").read_text(encoding="utf-8")
    for name in ("mass_matrix", "mass_coriolis_gravity", "forward_dynamics"):
        fn = next(f for f in module.functions if f.name == name)
        with_p, folded = lower(fn, module).ops, lower(fn, module, fold=True).ops
        block = header.split(f" * arm3_{name}: ", 1)[1].split("*/", 1)[0]
        assert f"ops: {with_p} with parameters from p, {folded} with ARM3_FOLD_PARAMS" in block, block


def test_cse_temporaries_are_numbered_in_evaluation_order():
    text = (h.GENERATED / "c" / "arm3.c").read_text(encoding="utf-8")
    for body in re.findall(r"\n\{\n(.*?)\n\}\n", text, flags=re.S):
        for branch in body.split("#else"):
            numbers = [int(n) for n in re.findall(r"const (?:arm3_real|int) _tmp(\d+) =", branch)]
            assert numbers == list(range(len(numbers))), f"temporaries out of order: {numbers}"
