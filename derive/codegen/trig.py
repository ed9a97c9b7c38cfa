"""sin/cos of joint-angle sums from sin/cos of single joints.

A libm sin or cos costs as much as 10-20 multiplications (far more on a
Cortex-M4F), and every trig argument of a planar arm is a sum of joint
angles. sin(a + b) = sin a cos b + cos a sin b (and the cosine likewise)
leaves one sin and one cos per joint, which compilers fuse into one sincos
call. Each identity costs 3 operations per sin or cos it defines, so the
split of each sum is planned over the whole function: a sum is split into
two parts whose sin and cos the function needs anyway where possible
(cos(q1+q2+q3) = cos q1 cos(q2+q3) - sin q1 sin(q2+q3) when M already needs
sin and cos of q2+q3), instead of always peeling off the last joint. Each
sum's sin and cos become placeholder symbols with their own definitions, so
SymPy cannot distribute constant factors over them and CSE keeps them as
temporaries. The identities are exact; rounding stays at the level of a
direct call.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import combinations

import sympy as sp

from .dag import rebuild

SIN, COS = "sin", "cos"


def requested_sums(exprs) -> dict[sp.Expr, set[str]]:
    """Every angle sum under a sin or cos, with which of the two is used."""
    found: dict[sp.Expr, set[str]] = {}
    seen, stack = set(), list(exprs)
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if isinstance(node, (sp.sin, sp.cos)) and node.args[0].is_Add:
            found.setdefault(node.args[0], set()).add(SIN if isinstance(node, sp.sin) else COS)
        stack.extend(node.args)
    return found


def plan_splits(requested: dict[sp.Expr, set[str]]) -> dict[sp.Expr, tuple[sp.Expr, sp.Expr]]:
    """For each sum, the two parts its sin/cos are built from.

    Sums are planned from the longest down (a split only creates shorter
    sums). Either identity needs sin and cos of both parts; a part that is a
    single term is free (its sincos is a libm call the function makes
    anyway), a sum part costs one definition for each of its sin and cos
    the function does not already need. The cheapest split wins; ties keep
    the first in SymPy's canonical term order, so the plan is deterministic.
    """
    need = {angle: set(kinds) for angle, kinds in requested.items()}
    split: dict[sp.Expr, tuple[sp.Expr, sp.Expr]] = {}
    while True:
        pending = [a for a in need if a not in split]
        if not pending:
            return split
        angle = min(pending, key=lambda a: (-len(a.args), sp.srepr(a)))  # srepr: hash-independent
        terms = sp.Add.make_args(angle)
        best = None
        for size in range(1, len(terms) // 2 + 1):
            for chosen in combinations(range(len(terms)), size):
                first = sp.Add(*[terms[i] for i in chosen])
                rest = sp.Add(*[t for i, t in enumerate(terms) if i not in chosen])
                cost = sum(len({SIN, COS} - need.get(part, set())) for part in (first, rest) if part.is_Add)
                if best is None or cost < best[0]:
                    best = (cost, first, rest)
        assert best is not None  # every sum of two or more terms has a split
        _, first, rest = best
        split[angle] = (first, rest)
        for part in (first, rest):
            if part.is_Add:
                need.setdefault(part, set()).update({SIN, COS})


class JointTrig:
    """Placeholders and their definitions, shared by all outputs of a function."""

    def __init__(self, split: dict[sp.Expr, tuple[sp.Expr, sp.Expr]]):
        self.split = split
        self.memo: dict[sp.Expr, tuple[sp.Expr, sp.Expr]] = {}
        self.definitions: list[tuple[sp.Symbol, sp.Expr]] = []

    def sin_cos(self, angle: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        if angle in self.memo:
            return self.memo[angle]
        if not angle.is_Add:
            out = (sp.sin(angle), sp.cos(angle))
        else:
            first, rest = self.split[angle]
            (s_a, c_a), (s_b, c_b) = self.sin_cos(first), self.sin_cos(rest)
            k = len(self.memo)
            s, c = sp.Dummy(f"s{k}", real=True), sp.Dummy(f"c{k}", real=True)
            self.definitions += [(s, s_a * c_b + c_a * s_b), (c, c_a * c_b - s_a * s_b)]
            out = (s, c)
        self.memo[angle] = out
        return out

    def rewrite(self, expr: sp.Expr, cache: dict) -> sp.Expr:
        def node_rewrite(node):
            if isinstance(node, (sp.sin, sp.cos)) and node.args[0].is_Add:
                s, c = self.sin_cos(node.args[0])
                return s if isinstance(node, sp.sin) else c
            return node

        return rebuild(expr, node_rewrite, cache)


def joint_trig(outputs: Sequence[Sequence[sp.Expr]]):
    """(rewritten outputs, [(placeholder, definition), ...] in dependency order)."""
    flat = [sp.sympify(x) for out in outputs for x in out]
    jt = JointTrig(plan_splits(requested_sums(flat)))
    cache: dict = {}
    rewritten = [tuple(jt.rewrite(x, cache) for x in out) for out in outputs]
    return rewritten, jt.definitions


def libm_calls(exprs) -> int:
    """Distinct trig arguments: a sin and a cos of one argument fuse into one sincos."""
    seen, args = set(), set()
    stack = list(exprs)
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if isinstance(node, (sp.sin, sp.cos)):
            args.add(node.args[0])
        stack.extend(node.args)
    return len(args)
