"""Entry points that take each joint's sine and cosine as inputs.

A caller that already holds sin(q_i) and cos(q_i) - a simulator that
propagates them through its RK4 stages, firmware with a hardware or table
sincos - should not pay for libm again in every call. For the functions
named by sincos_names the C target also emits ``<name>_sc``: the same
arguments behind two leading arrays sin_q[n], cos_q[n], and a body that is
the joint-trig lowering of the function (every trig term a polynomial in the
per-joint sines and cosines, cse.lower(..., trig="joint")) with sin(q_i) and
cos(q_i) read from those arrays. q itself stays an input: some outputs use
the angle (phi = q1 + ... + qn, q - q_d); where none does it is ignored.

The inputs are trusted: sin_q[i] and cos_q[i] must be the sine and cosine of
q[i] to rounding (nothing checks sin^2 + cos^2 = 1). A NaN or Inf angle gives
NaN sines, so NaN still reaches the outputs.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from .cse import Lowered, count_ops, lower
from .dag import rebuild
from .spec import Arg, FunctionSpec, ModuleSpec
from .trig import libm_calls

# The model terms the closed-loop simulator calls every step or RK4 stage, and
# those a caller evaluates several of at one state (M, C, g, J: one sincos per
# joint for all of them). Every controller and the observer's functions get an
# _sc entry too (they run every control step), taken from the spec: a
# controller added there gets one without an edit here.
MODEL_TERMS = (
    "fk",
    "fk_quaternion",  # this and the next three: spatial chains only
    "jacobian",
    "jacobian_tool",
    "fk_jacobian",
    "jacobian_dot_times_dq",
    "forward_dynamics",
    "inverse_dynamics",
    "mass_matrix",
    "coriolis_matrix",
    "coriolis_torque",
    "gravity_torque",
    "mass_coriolis_gravity",
    "momentum",
    "model_terms",
    # Identification evaluates these at every sample of a log.
    "torque_regressor",
    "momentum_regressor",
    "base_torque_regressor",
    "base_momentum_regressor",
)
SUFFIX = "_sc"
TRIG_FORM = "inputs"  # Lowered.trig of a variant: sin/cos of the joints come from the arguments


def sincos_args(fn: FunctionSpec) -> tuple[Arg, Arg]:
    q = tuple(fn.input("q").values)
    n = len(q)
    sin_q = Arg(
        "sin_q",
        (n,),
        "sin(q_i), as computed by the caller (must be sin of q to rounding)",
        tuple(f"sin q{i + 1}" for i in range(n)),
        tuple(sp.Symbol(f"sin_{s.name}", real=True) for s in q),
    )
    cos_q = Arg(
        "cos_q",
        (n,),
        "cos(q_i), as computed by the caller (must be cos of q to rounding)",
        tuple(f"cos q{i + 1}" for i in range(n)),
        tuple(sp.Symbol(f"cos_{s.name}", real=True) for s in q),
    )
    return sin_q, cos_q


def sincos_variant(module: ModuleSpec, fn: FunctionSpec) -> FunctionSpec:
    """The spec of <name>_sc: sin_q, cos_q, then fn's own inputs; fn's outputs."""
    sin_q, cos_q = sincos_args(fn)
    doc = f"As {module.robot}_{fn.name}, with sin(q_i), cos(q_i) given in sin_q, cos_q instead of computed."
    return replace(fn, name=fn.name + SUFFIX, doc=doc, inputs=(sin_q, cos_q) + fn.inputs)


def sincos_names(module: ModuleSpec) -> tuple[str, ...]:
    """The functions with an _sc entry: the model terms this robot has, then its controllers and the
    observer's functions in spec order."""
    present = {fn.name for fn in module.functions}
    rest = [fn.name for fn in module.functions if fn.controller] + [fn.name for fn in module.functions if fn.uses_state]
    return tuple(name for name in MODEL_TERMS if name in present) + tuple(rest)


def sincos_functions(module: ModuleSpec) -> list[tuple[FunctionSpec, FunctionSpec]]:
    """(original, variant) for every function with an _sc entry."""
    by_name = {fn.name: fn for fn in module.functions}
    return [(by_name[name], sincos_variant(module, by_name[name])) for name in sincos_names(module)]


def substitute_joint_trig(lowered: Lowered, joints, sines, cosines) -> Lowered:
    """sin(q_i) -> sin_q_i, cos(q_i) -> cos_q_i in a joint-trig lowering.

    Temporaries that were only a joint's sin or cos become the input symbol
    itself; the rest are renumbered _tmp0, _tmp1, ... in the same order.
    Any trig term left (an argument that is not a single joint) stays a libm
    call and is counted in ``calls``.
    """
    table = {}
    for q, s, c in zip(joints, sines, cosines):
        table[sp.sin(q)] = s
        table[sp.cos(q)] = c
    if lowered.shared:
        temps, outputs = _substitute_shared(lowered, table, ("sincos", tuple(joints), tuple(sines), tuple(cosines)))
    else:

        def swap(expr):
            return rebuild(sp.sympify(expr), lambda node: table.get(node, node), {})

        alias: dict[sp.Symbol, sp.Expr] = {}
        kept = []
        for sym, expr in lowered.temps:
            new = swap(expr)
            if new.is_Symbol:
                alias[sym] = alias.get(new, new)
            else:
                kept.append((sym, new))
        names = {sym: sp.Symbol(f"_tmp{k}", real=True) for k, (sym, _) in enumerate(kept)}
        rename = {**alias, **names}
        temps = tuple((names[sym], expr.xreplace(rename) if rename else expr) for sym, expr in kept)
        outputs = tuple(tuple(swap(x).xreplace(rename) if rename else swap(x) for x in out) for out in lowered.outputs)
    calls = libm_calls([e for _, e in temps] + [x for out in outputs for x in out])
    return Lowered(
        temps, outputs, count_ops(temps, outputs), calls, TRIG_FORM, shared=lowered.shared, caches=lowered.caches
    )


def _substitute_shared(lowered: Lowered, table: dict, key: tuple):
    """The swap for a slice of one shared lowering: module-wide names are kept (lines shared by many
    functions print once), and a temporary that is only a joint's sin or cos is replaced by the input
    symbol wherever it is read. Both are facts of the expressions alone, so one cache and one alias table
    serve every slice (each slice is closed under dependencies, so a temporary's aliases are known before
    it is read)."""
    assert lowered.caches is not None, "a shared slice carries its lowering's caches (shared_lowering.py)"
    cache, alias = lowered.caches.setdefault(key, ({}, {}))

    def swap(expr):
        return rebuild(sp.sympify(expr), lambda node: table.get(node) or alias.get(node, node), cache)

    kept = []
    for sym, expr in lowered.temps:
        new = swap(expr)
        if new.is_Symbol:
            alias[sym] = new
        else:
            kept.append((sym, new))
    outputs = tuple(tuple(swap(x) for x in out) for out in lowered.outputs)
    return tuple(kept), outputs


def lower_sincos(
    module: ModuleSpec, fn: FunctionSpec, variant: FunctionSpec, fold: bool, joint_lowered: Lowered | None = None
) -> Lowered:
    """The variant's body: fn lowered in the joint trig form (or the given
    lowering when it already is), joint sines and cosines substituted."""
    if joint_lowered is None or joint_lowered.trig != "joint":
        joint_lowered = lower(fn, module, fold=fold, trig="joint")
    sin_q, cos_q = variant.inputs[0], variant.inputs[1]
    return substitute_joint_trig(joint_lowered, tuple(fn.input("q").values), sin_q.values, cos_q.values)
