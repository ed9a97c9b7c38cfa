"""What every target prints alike: exact literals and nested conditionals.

Each printer mixes this in before its SymPy base class and supplies
``_select(cond, then, otherwise)``, its target's spelling of a conditional;
the C printer also overrides ``_literal`` with its scalar-type macro.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .literals import real_literal


class SharedPrinting:
    def doprint(self, expr, assign_to=None):
        """The base printer's text, memoised by expression: a spatial chain's functions share
        thousands of lines under the same names (codegen/shared_lowering.py)."""
        if assign_to is not None:
            return super().doprint(expr, assign_to)
        memo = self.__dict__.setdefault("_printed", {})
        text = memo.get(expr)
        if text is None:
            text = memo[expr] = super().doprint(expr)
        return text

    def _as_ordered_terms(self, expr, order=None):
        """The base printer's order of a sum's terms, shared by every printer: sorting them is most of
        the printing time, and the C, numpy and CasADi targets print the same sums."""
        order = order or self.order
        if order in ("old", "none"):
            return super()._as_ordered_terms(expr, order)
        return list(_ordered_terms(expr, order))

    def _literal(self, value) -> str:
        text = real_literal(value)
        return f"({text})" if text.startswith("-") else text

    def _print_Integer(self, expr):
        return self._literal(expr)

    def _print_Rational(self, expr):
        return self._literal(expr)

    def _print_Float(self, expr):
        return self._literal(expr)

    def _select(self, cond: str, then: str, otherwise: str) -> str:
        raise NotImplementedError

    def _print_Piecewise(self, expr):
        if expr.args[-1].cond != sp.true:
            raise ValueError("Piecewise without a default branch")
        *pieces, (default, _) = expr.args
        text = self._print(default)
        for value, cond in reversed(pieces):
            text = self._select(self._print(cond), self._print(value), text)
        return text

    def _print_zero_unless_nan(self, expr):
        # Left to right from the 0: every partial product is +-0 or NaN, never an overflow.
        factors = [self._print(a) if a.is_Symbol else f"({self._print(a)})" for a in expr.args]
        return "*".join([self._literal(0)] + factors)


@lru_cache(maxsize=1 << 17)
def _ordered_terms(expr, order) -> tuple:
    """expr.as_ordered_terms(order), what sympy's Printer._as_ordered_terms returns for a sorting
    order, memoised by expression (an expression's order is a function of it alone)."""
    return tuple(expr.as_ordered_terms(order=order))
