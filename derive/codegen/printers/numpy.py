"""numpy printer: element-wise expressions over arrays of any batch shape."""
from __future__ import annotations

import sympy as sp
from sympy.printing.numpy import NumPyPrinter as _SympyNumPyPrinter

from .literals import real_literal


class NumpyPrinter(_SympyNumPyPrinter):
    """Constants as exact double literals; Piecewise as numpy.where."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "strict": True})

    def _literal(self, value) -> str:
        text = real_literal(value)
        return f"({text})" if text.startswith("-") else text

    def _print_Integer(self, expr):
        return self._literal(expr)

    def _print_Rational(self, expr):
        return self._literal(expr)

    def _print_Float(self, expr):
        return self._literal(expr)

    def _print_Pow(self, expr, rational=False):
        if expr.exp.is_Integer:
            base = self.parenthesize(expr.base, 60)     # above ** precedence: always bracket compound bases
            exp = int(expr.exp)
            return f"{base}**{exp}" if exp > 0 else f"1.0/{base}**{-exp}" if exp < -1 else f"1.0/{base}"
        if expr.exp == sp.S.Half:
            return f"numpy.sqrt({self._print(expr.base)})"
        if expr.exp == -sp.S.Half:
            return f"1.0/numpy.sqrt({self._print(expr.base)})"
        return super()._print_Pow(expr, rational=rational)

    def _print_Piecewise(self, expr):
        if expr.args[-1].cond != sp.true:
            raise ValueError("Piecewise without a default branch")
        *pieces, (default, _) = expr.args
        text = self._print(default)
        for value, cond in reversed(pieces):
            text = f"numpy.where({self._print(cond)}, {self._print(value)}, {text})"
        return text

    def _print_zero_unless_nan(self, expr):
        return f"0.0*({self._print(expr.args[0])})"
