"""CasADi printer: Python source building SX expressions."""

from __future__ import annotations

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .shared import SharedPrinting


class CasadiPrinter(SharedPrinting, PythonCodePrinter):
    """sin/cos/sqrt/fabs from casadi, Piecewise as casadi.if_else."""

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "strict": True})

    def _function(self, name, expr):
        return f"casadi.{name}({self._print(expr.args[0])})"

    def _print_sin(self, expr):
        return self._function("sin", expr)

    def _print_cos(self, expr):
        return self._function("cos", expr)

    def _print_Abs(self, expr):
        return self._function("fabs", expr)

    def _print_Pow(self, expr, rational=False):
        base = self.parenthesize(expr.base, 60)
        if expr.exp == sp.S.Half:
            return f"casadi.sqrt({self._print(expr.base)})"
        if expr.exp == -sp.S.Half:
            return f"1.0/casadi.sqrt({self._print(expr.base)})"
        if expr.exp.is_Integer:
            exp = int(expr.exp)
            return f"{base}**{exp}" if exp > 0 else f"1.0/{base}**{-exp}" if exp < -1 else f"1.0/{base}"
        return f"{base}**({self._print(expr.exp)})"

    def _print_Relational(self, expr):
        lhs = self.parenthesize(expr.lhs, 60)
        rhs = self.parenthesize(expr.rhs, 60)
        return f"({lhs} {expr.rel_op} {rhs})"

    def _print_zero_unless_nan(self, expr):
        # CasADi folds 0 * x to 0 when it builds the graph: the module's helper
        # tests finiteness instead (templates/casadi/functions.py.j2).
        return f"_zero_unless_nan({', '.join(self._print(a) for a in expr.args)})"

    def _select(self, cond, then, otherwise):
        return f"casadi.if_else({cond}, {then}, {otherwise})"
