"""A straight-line program of named scalar intermediates, and its forward- and reverse-mode derivatives.

The recursive algorithms (derive/spatial/derivation.py) write every component of
every intermediate vector as one short definition ``t = expr`` over inputs,
parameters and earlier names, instead of one expanded expression per output:
expanded, a 7-joint arm's M(q) is millions of terms; named, it is a few thousand
short lines. Exact numbers fold as the program is written: an expression that is
a number, a symbol or a number times a symbol is never named, so the zeros and
+-1 of an axis-aligned chain vanish before any CSE runs. Identical expressions
share one name (so g, C dq and the full inverse dynamics reuse the kinematics).

The order of ``definitions`` is the order they were written, which depends only
on the chain: generation is byte-for-byte repeatable.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy as sp

from ..codegen.dag import rebuild

_ONE = sp.Integer(1)


def _inline(expr: sp.Expr) -> bool:
    """Kept inline rather than named: numbers, symbols and number * symbol."""
    if expr.is_Number or expr.is_Symbol:
        return True
    if expr.is_Mul and len(expr.args) == 2:
        a, b = expr.args
        return (a.is_Number and b.is_Symbol) or (b.is_Number and a.is_Symbol)
    return False


class Program:
    """Named definitions ``(symbol, expr)`` in evaluation order."""

    def __init__(self, prefix: str = "_v"):
        self.prefix = prefix
        self.definitions: list[tuple[sp.Symbol, sp.Expr]] = []
        self._by_expr: dict[sp.Expr, sp.Symbol] = {}
        self._table: dict[sp.Symbol, sp.Expr] = {}
        # d/dt of the trig names: sin(q) -> cos(q) dq, cos(q) -> -sin(q) dq (see trig()).
        self._trig: dict[sp.Symbol, tuple[str, sp.Symbol, sp.Symbol]] = {}

    def name(self, expr) -> sp.Expr:
        expr = sp.sympify(expr)
        if _inline(expr):
            return expr
        known = self._by_expr.get(expr)
        if known is not None:
            return known
        sym = sp.Symbol(f"{self.prefix}{len(self.definitions)}", real=True)
        self.definitions.append((sym, expr))
        self._by_expr[expr] = sym
        self._table[sym] = expr
        return sym

    def vector(self, exprs: Iterable) -> list[sp.Expr]:
        return [self.name(e) for e in exprs]

    def matrix(self, m: sp.Matrix) -> sp.Matrix:
        return sp.Matrix(m.rows, m.cols, [self.name(e) for e in m])

    def trig(self, angle: sp.Symbol) -> tuple[sp.Expr, sp.Expr]:
        """sin and cos of a joint angle, one name each."""
        s, c = self.name(sp.sin(angle)), self.name(sp.cos(angle))
        self._trig[s] = ("sin", angle, c)
        self._trig[c] = ("cos", angle, s)
        return s, c

    def definition(self, sym: sp.Symbol) -> sp.Expr:
        return self._table[sym]

    def is_name(self, sym) -> bool:
        return sym in self._table

    # ------------------------------------------------------------ derivatives

    def tangent(self, seeds: dict[sp.Symbol, sp.Expr], roots: Sequence[sp.Expr]) -> list[sp.Expr]:
        """Forward-mode derivative of ``roots`` along an input direction.

        ``seeds`` maps input symbols (joint angles) to their tangents (dq_i for
        d/dt, 1 for d/dq_j). Only the names the roots depend on are visited, in
        program order; a name whose tangent is exactly 0 gets none, so the
        derivative of an early link's quantity along a later joint costs nothing.
        """
        needed = self._needed(roots)
        tangents: dict[sp.Symbol, sp.Expr] = {}

        def d(expr: sp.Expr) -> sp.Expr:
            return _derivative(expr, lambda x: tangents.get(x, seeds.get(x)), {})

        for sym, expr in self.definitions:
            if sym not in needed:
                continue
            if sym in self._trig:
                kind, angle, other = self._trig[sym]
                seed = seeds.get(angle)
                if seed is None or seed == 0:
                    continue
                value = other * seed if kind == "sin" else -other * seed
            else:
                value = d(expr)
            value = self.name(sp.expand(value)) if value != 0 else value
            if value != 0:
                tangents[sym] = value
        return [self.name(sp.expand(d(sp.sympify(r)))) for r in roots]

    def gradient(self, root: sp.Expr, wrt: Sequence[sp.Symbol]) -> list[sp.Expr]:
        """Reverse-mode derivative of one scalar ``root`` by each input of ``wrt`` (joint angles).

        One backward pass over the names ``root`` depends on, in reverse program order: a name's
        adjoint is the sum of its uses' adjoints times the partials of those uses, named once all its
        uses are done (they come later in the program). Its cost is a small multiple of evaluating
        ``root`` whatever ``len(wrt)``; forward mode (``tangent``) pays one pass per input. No
        division is added: a root free of divisions (a Cauchy-Binet determinant) keeps a gradient
        that is finite everywhere.
        """
        root = sp.sympify(root)
        inputs = set(wrt)
        needed = self._needed([root])
        uses: dict[sp.Symbol, list[sp.Expr]] = {}  # name or input -> adjoint * partial, one per use

        def push(expr: sp.Expr, adjoint: sp.Expr) -> None:
            for x in sorted(expr.free_symbols, key=lambda s: s.name):
                if x in needed or x in inputs:
                    partial = _derivative(expr, lambda s, x=x: _ONE if s == x else None, {})
                    if partial != 0:
                        uses.setdefault(x, []).append(adjoint * partial)

        push(root, _ONE)
        for sym, expr in reversed(self.definitions):
            if sym not in uses:
                continue
            adjoint = self.name(sp.expand(sp.Add(*uses.pop(sym))))
            if adjoint == 0:
                continue
            if sym in self._trig:  # d sin(q) = cos(q) dq, d cos(q) = -sin(q) dq, with the other's name
                kind, angle, other = self._trig[sym]
                if angle in inputs:
                    uses.setdefault(angle, []).append(adjoint * other if kind == "sin" else -adjoint * other)
                continue
            push(expr, adjoint)
        return [self.name(sp.expand(sp.Add(*uses.get(x, [])))) for x in wrt]

    def _needed(self, roots: Sequence[sp.Expr]) -> set[sp.Symbol]:
        out: set[sp.Symbol] = set()
        stack = [s for r in roots for s in sp.sympify(r).free_symbols if s in self._table]
        while stack:
            s = stack.pop()
            if s in out:
                continue
            out.add(s)
            stack.extend(x for x in self._table[s].free_symbols if x in self._table and x not in out)
        return out


def _derivative(expr: sp.Expr, tangent_of, memo: dict) -> sp.Expr:
    """d expr along the tangents of its symbols (tangent_of(symbol): an expression or None for 0),
    by the sum, product and power rules on the tree; anything else by SymPy's diff."""
    zero = sp.Integer(0)
    if expr in memo:
        return memo[expr]
    if expr.is_Symbol:
        t = tangent_of(expr)
        out = zero if t is None else t
    elif expr.is_Number:
        out = zero
    elif expr.is_Add:
        out = sp.Add(*[_derivative(a, tangent_of, memo) for a in expr.args])
    elif expr.is_Mul:
        args = expr.args
        terms = []
        for i, a in enumerate(args):
            da = _derivative(a, tangent_of, memo)
            if da != 0:
                terms.append(sp.Mul(*(args[:i] + (da,) + args[i + 1 :])))
        out = sp.Add(*terms)
    elif expr.is_Pow and expr.exp.is_Number:
        db = _derivative(expr.base, tangent_of, memo)
        out = zero if db == 0 else expr.exp * expr.base ** (expr.exp - 1) * db
    else:
        out = zero
        for x in sorted(expr.free_symbols, key=lambda s: s.name):
            t = tangent_of(x)
            if t is not None and t != 0:
                out += expr.diff(x) * t
    memo[expr] = out
    return out


def fold_definitions(
    definitions: Sequence[tuple[sp.Symbol, sp.Expr]], values: dict
) -> tuple[list[tuple[sp.Symbol, sp.Expr]], dict]:
    """Substitute ``values`` (the robot's parameters) into a program and propagate
    what becomes a number or a symbol: a definition that folds to 0 disappears, and
    every later use sees the 0. Returns the definitions left and the substitution
    (parameters and folded names) to apply to the outputs."""
    subs = dict(values)
    kept = []
    for sym, expr in definitions:
        folded = rebuild(expr, lambda node: subs.get(node, node), {}) if expr.free_symbols & subs.keys() else expr
        if _inline(folded):
            subs[sym] = folded
        else:
            kept.append((sym, folded))
    return kept, subs
