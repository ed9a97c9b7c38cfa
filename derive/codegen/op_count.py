"""sympy.count_ops(expr) as an integer, without building the symbolic tally.

SymPy's count_ops (visual=False) collects one symbol per operation (NEG, DIV,
ADD, ...) into a SymPy expression and sums its coefficients: most of its time
goes into building that expression and into ``fraction`` for every product.
This is the same walk, counting integers, with ``fraction`` skipped for the
products that have no denominator. The headers print these counts, so they must
equal SymPy's exactly: tests/test_op_count.py compares the two on every
temporary of the shipped robots' generated functions.
"""

from __future__ import annotations

import sympy as sp
from sympy.concrete.summations import Sum
from sympy.core.function import Derivative
from sympy.core.operations import LatticeOp
from sympy.integrals.integrals import Integral
from sympy.simplify.radsimp import fraction

_ONE, _NEG_ONE, _E = sp.S.One, sp.S.NegativeOne, sp.S.Exp1


def _isneg(a) -> bool:
    """sympy.core.function._coeff_isneg."""
    if a.is_MatMul:
        a = a.args[0]
    if a.is_Mul:
        a = a.args[0]
    return a.is_Number and a.is_extended_negative


def _has_denominator(mul) -> bool:
    """False only when ``fraction(mul)`` is surely (mul, 1): no rational coefficient with a
    denominator, no power but to a positive integer, no exp() factor; else ask ``fraction``."""
    for f in mul.args:
        if f.is_Rational:
            if f.q != 1:
                return True
        elif f.is_Pow:
            if not (f.exp.is_Integer and f.exp > 0):
                return True
        elif f.func is sp.exp:
            return True
    return False


def count_ops(expr) -> int:
    """Equal to ``sympy.count_ops(expr)`` for every Expr (not for relationals at the top level)."""
    expr = sp.sympify(expr)
    if not isinstance(expr, sp.Expr) or expr.is_Relational:
        return int(sp.count_ops(expr))
    total = 0
    args = [expr]
    while args:
        a = args.pop()
        if a.is_Rational:
            if a is not _ONE:
                if a.p < 0:
                    total += 1
                if a.q != 1:
                    total += 1
                continue
        elif a.is_Mul or a.is_MatMul:
            if _isneg(a):
                total += 1
                if a.args[0] is _NEG_ONE:
                    a = a.as_two_terms()[1]
                else:
                    a = -a
            if a.is_Mul and not _has_denominator(a):
                n, d = a, _ONE
            else:
                n, d = fraction(a)
            if n.is_Integer:
                total += 1
                if n < 0:
                    total += 1
                args.append(d)
                continue
            elif d is not _ONE:
                if not d.is_Integer:
                    args.append(d)
                total += 1
                args.append(n)
                continue
        elif a.is_Add or a.is_MatAdd:
            aargs = list(a.args)
            negs = 0
            for i, ai in enumerate(aargs):
                if _isneg(ai):
                    negs += 1
                    args.append(-ai)
                else:
                    args.append(ai)
                if i > 0:
                    total += 1  # ADD or SUB
            if negs == len(aargs):
                total += 1  # -x - y = NEG + SUB
            continue
        if a.is_Pow and a.exp is _NEG_ONE:
            total += 1
            args.append(a.base)
            continue
        if a == _E:
            total += 1
            continue
        if a.is_Pow and a.base == _E:
            total += 1
            args.append(a.exp)
            continue
        if a.is_Mul or isinstance(a, LatticeOp):
            total += len(a.args) - 1
        elif a.args and (a.is_Pow or a.is_Function or isinstance(a, (Derivative, Integral, Sum))):
            total += 1
        if not a.is_Symbol:
            args.extend(a.args)
    return total
