"""C99 printer: one source for float and double.

Literals go through PREFIX_LIT(x) (pasted to x##f in float builds) and math
calls through PREFIX_SIN / _COS / _SQRT / _FABS (sinf ... in float builds), so
a float build never promotes to double. Integer powers become products,
x^-1 a division, x^(1/2) a square root: no pow() in the generated code.
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE, precedence

from .literals import real_literal
from .shared import SharedPrinting

MAX_PRODUCT_POWER = 4  # x^k for |k| <= 4 as a product; beyond that a pow() call


class CPrinter(SharedPrinting, C99CodePrinter):
    """Prints SymPy expressions as C99 over the macros of one generated module."""

    def __init__(self, macro_prefix: str):
        super().__init__({"strict": True})
        self.macro = macro_prefix

    # numbers --------------------------------------------------------------
    def _literal(self, value) -> str:
        text = real_literal(value)
        if text.startswith("-"):
            return f"(-{self.macro}_LIT({text[1:]}))"
        return f"{self.macro}_LIT({text})"

    def _print_One(self, expr):
        return self._literal(expr)

    def _print_Zero(self, expr):
        return self._literal(expr)

    def _print_NegativeOne(self, expr):
        return self._literal(expr)

    def _print_Half(self, expr):
        return self._literal(expr)

    def _print_Mul(self, expr):
        # A rational coefficient prints as one literal, not (a/b).
        coeff, rest = expr.as_coeff_Mul()
        if coeff.is_Rational and not coeff.is_Integer and rest is not sp.S.One:
            sign = "-" if coeff < 0 else ""
            return f"{sign}{self._literal(abs(coeff))}*{self.parenthesize(rest, PRECEDENCE['Mul'])}"
        return super()._print_Mul(expr)

    # powers and functions ---------------------------------------------------
    def _product(self, base: str, k: int) -> str:
        return "*".join([base] * k)

    def _print_Pow(self, expr):
        base, exp = expr.base, expr.exp
        b = self.parenthesize(base, PRECEDENCE["Mul"])
        if exp.is_Integer and 0 < exp <= MAX_PRODUCT_POWER:
            return f"({self._product(b, int(exp))})" if exp > 1 else b
        if exp.is_Integer and -MAX_PRODUCT_POWER <= exp < 0:
            k = int(-exp)
            den = b if k == 1 else f"({self._product(b, k)})"
            return f"{self._literal(1)}/{den}"
        if exp == sp.S.Half:
            return f"{self.macro}_SQRT({self._print(base)})"
        if exp == -sp.S.Half:
            return f"{self._literal(1)}/{self.macro}_SQRT({self._print(base)})"
        if exp.is_Rational and exp.q == 2 and abs(exp.p) <= 2 * MAX_PRODUCT_POWER + 1:
            k = (abs(int(exp.p)) - 1) // 2  # x^(k + 1/2) = x^k sqrt(x)
            root = f"{self.macro}_SQRT({self._print(base)})"
            text = f"{self._product(b, k)}*{root}"
            return f"{self._literal(1)}/({text})" if exp < 0 else f"({text})"
        return f"{self.macro}_POW({self._print(base)}, {self._print(exp)})"

    def _function(self, name: str, expr) -> str:
        return f"{self.macro}_{name}({self._print(expr.args[0])})"

    def _print_sin(self, expr):
        return self._function("SIN", expr)

    def _print_cos(self, expr):
        return self._function("COS", expr)

    def _print_Abs(self, expr):
        return self._function("FABS", expr)

    def _print_Function(self, expr):
        raise ValueError(f"no C printing rule for {expr.func}")

    # conditionals -----------------------------------------------------------
    def _select(self, cond, then, otherwise):
        return f"(({cond}) ? ({then}) : ({otherwise}))"

    def _print_Relational(self, expr):
        lhs = self.parenthesize(expr.lhs, precedence(expr))
        rhs = self.parenthesize(expr.rhs, precedence(expr))
        return f"{lhs} {expr.rel_op} {rhs}"


def is_condition(expr) -> bool:
    """Whether a CSE temporary holds a truth value (declared int in C)."""
    return isinstance(expr, (sp.core.relational.Relational, sp.logic.boolalg.BooleanFunction))
