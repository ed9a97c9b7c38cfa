"""One CSE per build for a module whose functions share one program (a spatial chain's).

A spatial chain's functions are slices of one straight-line program
(derive/spatial/program.py): M, C dq, g, the Jacobian, the projectors and every
law read the same kinematics. Lowering each function on its own repeats the
fold, the CSE and the counting of those shared lines dozens of times (a 7-joint
arm: about 30 s). Here the whole program and every function's outputs go
through one fold and one joint CSE per build; each function is then the
temporaries its outputs reach, in the shared evaluation order, under the shared
names (``_tmpK`` with gaps), so a line common to many functions is also printed
once (the targets memoise printing by expression).
"""

from __future__ import annotations

import sympy as sp

from ..spatial.program import fold_definitions
from .cse import Lowered, count_printed_ops, expr_ops, joint_cse
from .dag import rebuild, symbols_in
from .nan_guard import guard_piecewise
from .parallel import beside
from .spec import ModuleSpec
from .trig import libm_calls


def lower_shared(module: ModuleSpec, fold: bool, search: str = "full") -> dict[str, Lowered]:
    values_of = module.param_values
    definitions = list(module.program)
    if fold:
        definitions, values_of = fold_definitions(definitions, values_of)
    cache: dict = {}
    guard_cache: dict = {}
    outputs = []
    for fn in module.functions:
        for out in fn.outputs:
            values = [sp.sympify(v) for v in out.values]
            if fold:
                values = [rebuild(v, lambda node: values_of.get(node, node), cache) for v in values]
            outputs.append(tuple(guard_piecewise(v, guard_cache) for v in values))
    whole = joint_cse(outputs, definitions, trig="joint", search=search)
    table = dict(whole.temps)
    deps = {sym: [d for d in symbols_in([expr]) if d in table] for sym, expr in whole.temps}
    position = {sym: k for k, (sym, _) in enumerate(whole.temps)}
    ops = {sym: expr_ops(expr) for sym, expr in whole.temps}
    printed = {sym: count_printed_ops([(sym, expr)], []) for sym, expr in whole.temps}
    calls = {sym: libm_calls([expr]) for sym, expr in whole.temps}
    lowered: dict[str, Lowered] = {}
    caches: dict = {}  # for the passes over the slices (sincos_inputs): shared, like the names
    k = 0
    for fn in module.functions:
        outs = tuple(whole.outputs[k : k + len(fn.outputs)])
        k += len(fn.outputs)
        needed: set = set()
        stack = [s for s in symbols_in([x for out in outs for x in out]) if s in table]
        while stack:
            s = stack.pop()
            if s not in needed:
                needed.add(s)
                stack.extend(d for d in deps[s] if d not in needed)
        order = sorted(needed, key=position.__getitem__)
        temps = tuple((s, table[s]) for s in order)
        out_exprs = [x for out in outs for x in out]
        low = Lowered(
            temps,
            outs,
            sum(ops[s] for s in order) + sum(expr_ops(x) for x in out_exprs),
            sum(calls[s] for s in order) + libm_calls(out_exprs),
            "joint",
            shared=True,
            caches=caches,
        )
        low.__dict__["printed_ops"] = sum(printed[s] for s in order) + count_printed_ops([], outs)
        lowered[fn.name] = low
    return lowered


def lower_shared_builds(module: ModuleSpec) -> tuple[dict[str, Lowered], dict[str, Lowered]]:
    """(with parameters, folded): lower_shared of both builds, the folded one beside the other on a
    second core (parallel.beside; they are independent and take about as long). Its result comes back
    pickled, which keeps the caches its slices share; the names and order of the temporaries depend
    only on the expressions, so the output is the same either way."""
    with beside(lower_shared, module, True) as folded:
        return lower_shared(module, False), folded()
