"""One joint common-subexpression pass per function.

All outputs of a function go through a single ``sympy.cse`` call, so entries
share temporaries (M's symmetric halves, the trig terms of M, C dq and g).
Temporaries are named _tmp0, _tmp1, ... in the order CSE emits them, which
depends only on the expression trees (never on hash order).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import sympy as sp
from sympy.simplify.cse_main import tree_cse

from ..spatial.program import fold_definitions
from .dag import rebuild, symbols_in
from .nan_guard import extra_guard_ops, guard_piecewise
from .op_count import count_ops as fast_count_ops
from .spec import FunctionSpec, ModuleSpec
from .structure import restructure
from .trig import joint_trig, libm_calls

LIBM_CALL_COST = 10  # one sin/cos/sincos call, in arithmetic operations (a low estimate)


@dataclass(frozen=True)
class Lowered:
    """A function after CSE: temporaries in evaluation order, then outputs."""

    temps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[tuple[sp.Expr, ...], ...]  # one tuple per output Arg, row-major
    ops: int  # sympy count_ops over temps + outputs
    calls: int = 0  # libm trig calls (sin and cos of one argument: one)
    trig: str = "direct"  # direct sin/cos of sums, or "joint" (per-joint sincos)
    shared: bool = False  # a slice of a module-wide lowering (shared_lowering.py): temporaries keep its names
    # the caches of that module-wide lowering, one dict for all its slices (its names mean the same in each)
    caches: dict | None = field(default=None, compare=False, repr=False)

    def symbols_used(self) -> set[sp.Symbol]:
        """Every symbol the lowered body reads (inputs and parameters it needs)."""
        used: set[sp.Symbol] = set()
        for _, expr in self.temps:
            used |= expr.free_symbols
        for out in self.outputs:
            for x in out:
                used |= sp.sympify(x).free_symbols
        return used

    @cached_property
    def printed_ops(self) -> int:
        """ops with each literal one constant, as printed (for the header comments)."""
        return count_printed_ops(self.temps, self.outputs)

    @property
    def cost(self) -> int:
        """Weighted cost used to choose the trig form: ops + LIBM_CALL_COST per call."""
        return self.ops + LIBM_CALL_COST * self.calls


_OPS: dict = {}  # expression -> its count: a function of the expression alone


def expr_ops(expr) -> int:
    """sympy count_ops (op_count.py: the same count, faster), with each NaN guard counted as the
    multiplications it prints."""
    known = _OPS.get(expr)
    if known is None:
        known = _OPS[expr] = fast_count_ops(expr) + extra_guard_ops(expr)
    return known


def count_ops(temps, outputs) -> int:
    total = sum(expr_ops(v) for _, v in temps)
    return total + sum(expr_ops(x) for out in outputs for x in out)


def count_printed_ops(temps, outputs) -> int:
    """count_ops with every non-integer rational as the one literal the printers
    emit: SymPy counts 5/9 as a division and 981*x/200 as two operations,
    while the C source has 0.5555555555555556 and 4.905*x."""
    cache: dict = {}

    def as_literal(node):
        return sp.Float(node, 17) if node.is_Rational and not node.is_Integer else node

    def printed(expr):
        known = _PRINTED_OPS.get(expr)
        if known is None:
            known = _PRINTED_OPS[expr] = expr_ops(rebuild(expr, as_literal, cache))
        return known

    return sum(printed(v) for _, v in temps) + sum(printed(sp.sympify(x)) for out in outputs for x in out)


_PRINTED_OPS: dict = {}  # expression -> count_printed_ops of it alone


def joint_cse(
    outputs: Sequence[Sequence[sp.Expr]], definitions=(), trig: str = "direct", search: str = "full"
) -> Lowered:
    """CSE over every entry of every output at once.

    ``definitions`` are placeholders already bound to expressions (the joint
    trig terms); they go through the same CSE call and become temporaries,
    ordered so that each is defined before use, then everything is renamed
    _tmp0, _tmp1, ... in evaluation order.

    ``search="repeats"`` keeps only CSE's tree pass (repeated subexpressions), not its search for
    common parts of sums and products (opt_cse): for a program whose lines are already short
    and named (a spatial chain's) that search costs most of the time and finds little.
    """
    definitions = list(definitions)
    flat = [expr for _, expr in definitions] + [x for out in outputs for x in out]
    symbols = sp.numbered_symbols("_cse", cls=sp.Dummy, real=True)
    if search == "repeats":
        temps, reduced = tree_cse(flat, symbols, opt_subs={}, order="none")
    else:
        temps, reduced = sp.cse(flat, symbols=symbols, order="none")
    bound = list(temps) + [(sym, red) for (sym, _), red in zip(definitions, reduced[: len(definitions)])]
    reduced = reduced[len(definitions) :]
    factored = CommonFactors()
    bound = [(sym, factored(expr)) for sym, expr in bound]
    reduced = [factored(sp.sympify(x)) for x in reduced]
    bound = bound + factored.temps
    bound, reduced = _drop_aliases(bound, reduced)
    ordered = _dependency_order(_reachable(bound, reduced))
    names = {sym: sp.Symbol(f"_tmp{k}", real=True) for k, (sym, _) in enumerate(ordered)}
    temps = tuple((names[sym], expr.xreplace(names)) for sym, expr in ordered)
    grouped, i = [], 0
    for out in outputs:
        grouped.append(tuple(sp.sympify(x).xreplace(names) for x in reduced[i : i + len(out)]))
        i += len(out)
    calls = libm_calls([e for _, e in temps] + [x for out in grouped for x in out])
    return Lowered(temps, tuple(grouped), count_ops(temps, grouped), calls, trig)


class CommonFactors:
    """c*a + c*b + .. -> c*t with a new temporary t = a + b + .. (one multiply
    instead of one per term; c rational, a minus sign goes into t). CSE
    leaves these because SymPy distributes a number over a sum, so the sum
    must become a temporary to stay factored."""

    def __init__(self):
        self.temps: list[tuple[sp.Symbol, sp.Expr]] = []
        self.cache: dict = {}

    def __call__(self, expr: sp.Expr) -> sp.Expr:
        return rebuild(expr, self._factor_add, self.cache)

    def _factor_add(self, node: sp.Basic) -> sp.Basic:
        if not node.is_Add:
            return node
        groups: dict[sp.Rational, list[sp.Expr]] = {}
        for term in node.args:
            coeff, rest = term.as_coeff_Mul()
            if coeff.is_Rational and abs(coeff) != 1 and not rest.is_Number:
                groups.setdefault(abs(coeff), []).append(term)
        merged = {c: terms for c, terms in groups.items() if len(terms) > 1}
        if not merged:
            return node
        kept = [t for t in node.args if not any(t in terms for terms in merged.values())]
        for c, terms in sorted(merged.items(), key=lambda item: item[0]):
            t = sp.Dummy(f"f{len(self.temps)}", real=True)
            self.temps.append((t, sp.Add(*[term / c for term in terms])))
            kept.append(c * t)
        return sp.Add(*kept)


def _drop_aliases(bound: list, roots: list) -> tuple[list, list]:
    """A temporary that is only another symbol (two definitions CSE found equal) is replaced by it."""
    alias: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in bound:
        if expr.is_Symbol:
            alias[sym] = alias.get(expr, expr)
    if not alias:
        return bound, roots
    cache: dict = {}

    def swap(e):
        return rebuild(sp.sympify(e), lambda node: alias.get(node, node), cache)

    return [(sym, swap(expr)) for sym, expr in bound if sym not in alias], [swap(x) for x in roots]


def _reachable(bound: list, roots: list) -> list:
    """The temporaries the outputs use, directly or through other temporaries."""
    table = dict(bound)
    needed, stack = set(), [s for s in symbols_in(roots) if s in table]
    while stack:
        sym = stack.pop()
        if sym in needed:
            continue
        needed.add(sym)
        stack.extend(s for s in symbols_in([table[sym]]) if s in table and s not in needed)
    return [(sym, expr) for sym, expr in bound if sym in needed]


def _dependency_order(bound: list) -> list:
    """Stable topological order: each temporary after the ones it uses."""
    index = {sym: k for k, (sym, _) in enumerate(bound)}
    table = dict(bound)
    deps = {sym: [d for d in symbols_in([expr]) if d in index] for sym, expr in bound}
    done, out = set(), []

    def visit(sym):
        if sym in done:
            return
        done.add(sym)
        for d in sorted(deps[sym], key=index.get):
            visit(d)
        out.append((sym, table[sym]))

    for sym, _ in bound:
        visit(sym)
    return out


def lower(fn: FunctionSpec, module: ModuleSpec, fold: bool = False, trig: str | None = None) -> Lowered:
    """Fold the robot's values in (if asked), apply the output's chain rewrite,
    guard NaN through Piecewise defaults, then one joint CSE; with trig None,
    both trig forms are lowered and the one of lower weighted cost is kept
    (ties: direct). A function whose spec names its trig form gets that one."""
    trig = trig or fn.trig
    values_of = module.param_values
    params = set(values_of)
    definitions = list(fn.definitions)
    if fold and definitions:
        # Fold the parameters into the program and propagate what becomes a number (derive/spatial/program.py).
        definitions, values_of = fold_definitions(definitions, values_of)
    fold_cache: dict = {}  # shared across entries: they share subtrees
    guard_cache: dict = {}
    outputs = []
    for out in fn.outputs:

        def folded(exprs):
            exprs = tuple(sp.sympify(v) for v in exprs)
            if not fold:
                return exprs
            return tuple(rebuild(v, lambda node: values_of.get(node, node), fold_cache) for v in exprs)

        values = restructure(
            out.structure, folded(out.values), module.dq, params, tuple(folded(part) for part in out.system)
        )
        outputs.append(tuple(guard_piecewise(v, guard_cache) for v in values))
    if trig == "direct":
        return joint_cse(outputs, definitions)
    if trig == "joint":
        return lower_joint(outputs, definitions)
    direct, joint = joint_cse(outputs, definitions), lower_joint(outputs, definitions)
    return joint if joint.cost < direct.cost else direct


def lower_joint(outputs, program=()) -> Lowered:
    """The joint-trig form; a program's own intermediates (spatial chains) hold only single-joint trig."""
    rewritten, definitions = joint_trig(outputs)
    return joint_cse(rewritten, list(program) + list(definitions), trig="joint")
