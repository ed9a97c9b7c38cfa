"""One joint common-subexpression pass per function.

All outputs of a function go through a single ``sympy.cse`` call, so entries
share temporaries (M's symmetric halves, the trig terms of M, C dq and g).
Temporaries are named _tmp0, _tmp1, ... in the order CSE emits them, which
depends only on the expression trees (never on hash order).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import sympy as sp

from .dag import rebuild
from .nan_guard import guard_piecewise
from .spec import FunctionSpec, ModuleSpec
from .structure import restructure


@dataclass(frozen=True)
class Lowered:
    """A function after CSE: temporaries in evaluation order, then outputs."""
    temps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[sp.Expr, ...], ...]        # one tuple per output Arg, row-major
    ops: int                                         # sympy count_ops over temps + outputs


def count_ops(temps, outputs) -> int:
    total = sum(sp.count_ops(v) for _, v in temps)
    return total + sum(sp.count_ops(x) for out in outputs for x in out)


def joint_cse(outputs: Sequence[Sequence[sp.Expr]]) -> Lowered:
    """CSE over every entry of every output at once."""
    flat = [x for out in outputs for x in out]
    temps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("_tmp", real=True), order="none")
    grouped, i = [], 0
    for out in outputs:
        grouped.append(tuple(reduced[i:i + len(out)]))
        i += len(out)
    temps = tuple((sym, expr) for sym, expr in temps)
    return Lowered(temps, tuple(grouped), count_ops(temps, grouped))


def lower(fn: FunctionSpec, module: ModuleSpec, fold: bool = False) -> Lowered:
    """Fold the robot's values in (if asked), apply the output's chain rewrite,
    guard NaN through Piecewise defaults, then one joint CSE."""
    values_of = module.param_values
    params = set(values_of)
    fold_cache, guard_cache = {}, {}       # shared across entries: they share subtrees
    outputs = []
    for out in fn.outputs:
        values = tuple(sp.sympify(v) for v in out.values)
        if fold:
            values = tuple(rebuild(v, lambda node: values_of.get(node, node), fold_cache) for v in values)
        values = restructure(out.structure, values, module.dq, params)
        outputs.append(tuple(guard_piecewise(v, guard_cache) for v in values))
    return joint_cse(outputs)
