"""The emission pipeline's own facts: the chain rewrite before CSE is an exact
identity, the op count of M + C dq + g meets the issue's target, and CSE
temporaries are numbered in evaluation order."""
from __future__ import annotations

import re

import pytest
import sympy as sp

import codegen_helpers as h
from derive.codegen.cse import lower
from derive.codegen.structure import restructure

OP_TARGET = 60          # issue 3: M + C dq + g of the report's arm after CSE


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
            rewritten = restructure(arg.structure, tuple(sp.sympify(v) for v in arg.values), module.dq, params)
            for i, (old, new) in enumerate(zip(arg.values, rewritten)):
                assert _exactly_equal(old, new), f"{fn.name}.{arg.name}[{i}]: rewrite {new} != derivation {old}"
                checked += 1
    assert checked >= 4 * module.n, f"only {checked} entries carry a chain rewrite"


def test_mass_coriolis_gravity_of_the_report_arm_needs_at_most_60_ops_folded_with_direct_trig():
    module = h.module_spec(h.ARM3)
    fn = next(f for f in module.functions if f.name == "mass_coriolis_gravity")
    ops = lower(fn, module, fold=True, trig="direct").ops
    assert ops <= OP_TARGET, f"M + C dq + g takes {ops} ops after CSE with folded parameters (target {OP_TARGET})"


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
def test_emitted_trig_form_has_the_lower_weighted_cost(fold):
    """Per function the lowering keeps the trig form with fewer ops + LIBM_CALL_COST x calls."""
    module = h.module_spec(h.ARM3)
    for fn in module.functions:
        chosen = lower(fn, module, fold=fold)
        other = lower(fn, module, fold=fold, trig="joint" if chosen.trig == "direct" else "direct")
        assert chosen.cost <= other.cost, (
            f"{fn.name}: kept {chosen.trig} ({chosen.ops} ops, {chosen.calls} calls) over {other.trig} "
            f"({other.ops} ops, {other.calls} calls)")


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
