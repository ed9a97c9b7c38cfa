"""Bottom-up rewriting of SymPy expressions as DAGs.

The nested solves of the derivation (M^-1 via placeholders) share subtrees
heavily; SymPy's replace/xreplace walk them as trees, which is exponential
in the nesting (minutes for four links). Visiting each distinct node once
keeps the rewrites linear in the number of distinct subexpressions.
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp


def rebuild(expr: sp.Basic, transform: Callable[[sp.Basic], sp.Basic], cache: dict | None = None) -> sp.Basic:
    """transform applied bottom-up, each distinct node once."""
    cache = {} if cache is None else cache
    stack = [(expr, False)]
    while stack:
        node, children_done = stack.pop()
        if node in cache:
            continue
        if not node.args:
            cache[node] = transform(node)
            continue
        if not children_done:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args if a not in cache)
            continue
        args = tuple(cache[a] for a in node.args)
        rebuilt = node if all(x is y for x, y in zip(args, node.args)) else node.func(*args)
        cache[node] = transform(rebuilt)
    return cache[expr]


def symbols_in(exprs) -> set:
    """The free symbols of some expressions, each distinct node visited once."""
    seen, found = set(), set()
    stack = [sp.sympify(x) for x in exprs]
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if node.is_Symbol:
            found.add(node)
        stack.extend(node.args)
    return found
