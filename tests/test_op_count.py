"""derive/codegen/op_count.py counts exactly what sympy.count_ops counts (the headers print it)."""

from __future__ import annotations

import random

import pytest
import sympy as sp

from derive.codegen.generate import build_module, lower_all
from derive.codegen.op_count import count_ops
from derive.urdf import load_urdf
from tests.codegen_helpers import ARM3, ROOT, module_spec

x, y, z = sp.symbols("x y z", real=True)
SHAPES = [
    x / 2,
    -x / 3,
    -x - y,
    -x + y,
    x - y,
    1 / x,
    -1 / (x + y),
    x**2 / y**3,
    sp.Rational(-5, 9) * x * y / z,
    sp.sqrt(x**2 + 1),
    sp.exp(-x) * y,
    sp.sin(x + y) * sp.cos(z) - 2,
    sp.Piecewise((x, x > 0), (0, True)),
    sp.Max(x, y, z),
    -sp.Rational(1, 2),
    sp.Integer(-3),
    sp.S.One,
    sp.E,
    (x - 1) ** -2,
    2 / (3 * x),
]


def _random_expr(rng: random.Random, depth: int) -> sp.Expr:
    leaves = [x, y, z, sp.Integer(rng.randint(-3, 3)), sp.Rational(rng.randint(-5, 5), rng.randint(1, 4))]
    if depth == 0:
        return rng.choice(leaves)
    a, b = _random_expr(rng, depth - 1), _random_expr(rng, depth - 1)
    op = rng.randrange(6)
    if op == 0:
        return a + b
    if op == 1:
        return a - b
    if op == 2:
        return a * b
    if op == 3:
        return a / b if b != 0 else a
    if op == 4:
        return sp.sin(a) if rng.random() < 0.5 else sp.cos(b)
    return a ** rng.choice([2, 3, -1, -2, sp.Rational(1, 2)]) if a != 0 else b


@pytest.mark.parametrize("expr", SHAPES, ids=[str(e) for e in SHAPES])
def test_shapes_count_as_sympy(expr):
    """Each sign, division, power and function shape counts as in sympy.count_ops (a differing
    count would print a wrong ops line in every header)."""
    assert count_ops(expr) == sp.count_ops(expr)


def test_random_expressions_count_as_sympy():
    """500 seeded random expressions (nested sums, products, quotients, powers, trig) count as in SymPy."""
    rng = random.Random(20261223)
    for _ in range(500):
        expr = _random_expr(rng, 4)
        assert count_ops(expr) == sp.count_ops(expr), expr


def _module(name: str):
    """The report's arm by both routes: its YAML (per-function lowering) and its URDF (a spatial
    chain's one shared lowering, derive/codegen/shared_lowering.py)."""
    if name == "planar3_urdf":
        return build_module(load_urdf(ROOT / "robots" / "planar3.urdf", tip="tcp", name="arm3_urdf"))
    return module_spec(ARM3)


@pytest.mark.parametrize("name", ["planar3", "planar3_urdf"])
def test_every_generated_temporary_counts_as_sympy(name):
    """Every temporary and output of every lowered function of the report's arm, by the planar and the
    spatial route (both builds), counts as in SymPy: the headers' ops lines are sympy.count_ops's."""
    lowered = lower_all(_module(name))
    exprs = [e for pair in lowered.values() for low in pair for e in [v for _, v in low.temps]]
    exprs += [x for pair in lowered.values() for low in pair for out in low.outputs for x in out]
    mismatched = [e for e in exprs if count_ops(e) != sp.count_ops(e)]
    assert not mismatched, f"{len(mismatched)} of {len(exprs)} differ, e.g. {mismatched[0]}"
