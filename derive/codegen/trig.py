"""sin/cos of joint-angle sums from sin/cos of single joints.

A libm sin or cos costs as much as 10-20 multiplications (far more on a
Cortex-M4F), and every trig argument of a planar arm is a sum of joint
angles. sin(a + b) = sin a cos b + cos a sin b, applied recursively with the
last joint split off (so prefix sums are shared), leaves one sin and one cos
per joint, which compilers fuse into one sincos call. Each sum's sin and cos
become placeholder symbols with their own definitions, so SymPy cannot
distribute constant factors over them and CSE keeps them as temporaries.
The identity is exact; rounding stays at the level of a direct call.
"""
from __future__ import annotations

from typing import Sequence

import sympy as sp

from .dag import rebuild


class JointTrig:
    """Placeholders and their definitions, shared by all outputs of a function."""

    def __init__(self):
        self.memo: dict[sp.Expr, tuple[sp.Expr, sp.Expr]] = {}
        self.definitions: list[tuple[sp.Symbol, sp.Expr]] = []

    def sin_cos(self, angle: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        if angle in self.memo:
            return self.memo[angle]
        if not angle.is_Add:
            out = (sp.sin(angle), sp.cos(angle))
        else:
            args = sp.Add.make_args(angle)
            (s_a, c_a), (s_b, c_b) = self.sin_cos(sp.Add(*args[:-1])), self.sin_cos(args[-1])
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
    jt, cache = JointTrig(), {}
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
