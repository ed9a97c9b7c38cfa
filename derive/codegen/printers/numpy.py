"""numpy printer: element-wise expressions over arrays of any batch shape."""

from __future__ import annotations

import sympy as sp
from sympy.printing.numpy import NumPyPrinter as _SympyNumPyPrinter

from .shared import SharedPrinting


class NumpyPrinter(SharedPrinting, _SympyNumPyPrinter):
    """Constants as exact double literals; Piecewise as numpy.where."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "strict": True})

    def _print_Pow(self, expr, rational=False):
        if expr.exp.is_Integer:
            base = self.parenthesize(expr.base, 60)  # above ** precedence: always bracket compound bases
            exp = int(expr.exp)
            return f"{base}**{exp}" if exp > 0 else f"1.0/{base}**{-exp}" if exp < -1 else f"1.0/{base}"
        if expr.exp == sp.S.Half:
            return f"numpy.sqrt({self._print(expr.base)})"
        if expr.exp == -sp.S.Half:
            return f"1.0/numpy.sqrt({self._print(expr.base)})"
        return super()._print_Pow(expr, rational=rational)

    def _select(self, cond, then, otherwise):
        return f"numpy.where({cond}, {then}, {otherwise})"
