"""Program.gradient (derive/spatial/program.py), the reverse-mode derivative the manipulability gradient
of a spatial chain is built with, against two independent oracles: SymPy's diff of the whole expression
written out, and central finite differences of the program's own value; and against forward mode
(Program.tangent, one pass per joint), on a real chain's det(J J^T).

States are seeded; each test names the fact it checks and what a failure means.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
import urdf_helpers

from derive.spatial.derivation import derive_spatial
from derive.spatial.program import Program


def _value(pr: Program, root, values: dict) -> float:
    """root evaluated by running the program in floats (each name once, in program order)."""
    known = dict(values)
    needed = pr._needed([root])
    for sym, expr in pr.definitions:
        if sym in needed:
            known[sym] = sp.Float(expr.xreplace(known).evalf(30), 30)
    return float(sp.sympify(root).xreplace(known).evalf(30))


def _toy():
    """A program with every kind of line the chains write: joint trig names, a joint coordinate used
    directly (a prismatic joint), products, integer and fractional powers, a division and a sum."""
    q = sp.symbols("q1:4", real=True)
    pr = Program()
    s1, c1 = pr.trig(q[0])
    s2, c2 = pr.trig(q[1])
    a = pr.name(s1 * c2 + q[2] * c1)
    b = pr.name(a**2 + 3 * s2 * q[2])
    c = pr.name(sp.sqrt(b + 5) / (2 + c1 * c2))
    root = pr.name(c * a - b**3 / 7)
    inline = {s1: sp.sin(q[0]), c1: sp.cos(q[0]), s2: sp.sin(q[1]), c2: sp.cos(q[1])}
    whole = root
    for sym, expr in reversed(pr.definitions):
        whole = whole.xreplace({sym: expr})
    return pr, q, root, whole.xreplace(inline)


def test_reverse_mode_gradient_equals_sympy_diff_of_the_written_out_expression():
    """On a toy program (trig names, a coordinate used directly, powers, a square root, a division),
    d root / d q_j of Program.gradient equals SymPy's diff of the expression with every name inlined,
    at 20 seeded states to 1e-12 relative. A failure means an adjoint rule is wrong (the trig names'
    signs, a partial of a product or a power, or a use of a name counted twice or missed)."""
    pr, q, root, whole = _toy()
    grad = pr.gradient(root, q)
    rng = np.random.default_rng(20261224)
    for _ in range(20):
        point = dict(zip(q, (sp.Float(x, 30) for x in rng.uniform(-1.5, 1.5, 3))))
        for j in range(3):
            ours = _value(pr, grad[j], point)
            exact = float(sp.diff(whole, q[j]).xreplace(point).evalf(30))
            assert ours == pytest.approx(exact, rel=1e-12, abs=1e-12), f"d/dq{j + 1} at {point}"


@pytest.fixture(scope="module")
def mixed4():
    path, kwargs = urdf_helpers.arm("mixed4")
    from derive.urdf import load_urdf

    return derive_spatial(load_urdf(path, **kwargs))


def test_gram_determinant_gradient_is_forward_mode_and_finite_differences_on_a_prismatic_chain(mixed4):
    """On mixed4 (a prismatic joint, fixed links mid-chain, a locked joint), the reverse-mode gradient
    of a Cauchy-Binet Gram determinant, the kind the manipulability gradient is built from, equals
    forward mode along each joint (Program.tangent) to 1e-12 and central differences of the
    determinant itself (h = 1e-6) to 1e-7, relative to |grad|, at 5 seeded states. The determinant is
    the translational det(J_t J_t^T), 3 x 4 (the 6 x 4 one is identically 0 on 4 joints). A failure
    of the first means the two modes disagree; of the second that both are wrong (e.g. the prismatic
    coordinate, which enters the lines directly)."""
    pr, q = mixed4.program, list(mixed4.q)
    m2 = mixed4.expr["manipulability_translational"][0].base  # sqrt(det(J_t J_t^T))
    reverse = pr.gradient(m2, q)
    forward = [pr.tangent({q[j]: sp.Integer(1)}, [m2])[0] for j in range(len(q))]
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(5):
        x = rng.uniform(-1.2, 1.2, len(q))
        point = dict(zip(q, (sp.Float(v, 30) for v in x)))
        rev = np.array([_value(pr, g, point) for g in reverse])
        fwd = np.array([_value(pr, g, point) for g in forward])
        fd = []
        for j in range(len(q)):
            up, down = dict(point), dict(point)
            up[q[j]] = sp.Float(x[j] + h, 30)
            down[q[j]] = sp.Float(x[j] - h, 30)
            fd.append((_value(pr, m2, up) - _value(pr, m2, down)) / (2 * h))
        assert abs(_value(pr, m2, point)) > 1e-4, "the determinant must not vanish here (a vacuous check)"
        assert np.max(np.abs(fd)) > 1e-4, "nor its gradient"
        scale = max(1.0, float(np.max(np.abs(rev))))
        assert np.max(np.abs(rev - fwd)) <= 1e-12 * scale, (rev, fwd)
        assert np.max(np.abs(rev - np.array(fd))) <= 1e-7 * scale, (rev, fd)
