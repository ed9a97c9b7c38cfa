"""The dynamic-parameter regressor of a planar arm, and its base parameters, exactly.

Parameter vector theta (6n entries), link-major rigid-body part then friction:
    [m_1, mx_1, zz_1, ..., m_n, mx_n, zz_n, fv_1, fc_1, fo_1, ..., fv_n, fc_n, fo_n]
mx_i = m_i r_i (first moment about joint i), zz_i = I_i + m_i r_i^2 (z-inertia about joint i);
fv, fc, fo: viscous, Coulomb and offset joint torques. The joint torque is
    tau = M(q) ddq + C(q, dq) dq + g(q) + fv dq + fc sign(dq) + fo.
Link i's energies are linear in (m_i, mx_i, zz_i): T_i = 1/2 m |v_o|^2 + mx v_o . (w x e_i) + 1/2 zz w^2,
V_i = g0 (m y_o + mx sin theta_i). So Y is the Jacobian in theta of the derived M, C, g (the same model
every other function emits) once r = mx/m and I = zz - mx^2/m are substituted; linearity is asserted.

Base parameters: the regressor's columns, written as polynomials in s_i = sin q_i, c_i = cos q_i (reduced
modulo s^2 + c^2 = 1, a basis of the functions they span), dq, ddq and sign(dq), are exact vectors over the
field of the geometry (lengths, g0). Their reduced row echelon form, columns taken in the order zz, mx, m,
friction (so the classic grouping comes out: the masses fold into the links before them), gives the pivot
columns (the identifiable set) and every other column as an exact combination of them: theta_b = K theta
with Y theta = Y[:, pivots] theta_b. K is symbolic in the geometry; the pivots are checked at the robot
file's values (a gravity of 0, for one, leaves fewer identifiable parameters).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from .robot import Robot
from .symbols import RobotSymbols

TORQUE_MODEL = "tau = M ddq + C dq + g + fv dq + fc sign(dq) + fo = Y theta"
RIGID = ("m", "mx", "zz")
FRICTION = ("fv", "fc", "fo")
UNITS = {"m": "kg", "mx": "kg m", "zz": "kg m^2", "fv": "N m s/rad", "fc": "N m", "fo": "N m"}
MEANING = {
    "m": "mass of link {i}",
    "mx": "first moment m{i} r{i} of link {i} about joint {i}",
    "zz": "z-inertia I{i} + m{i} r{i}^2 of link {i} about joint {i}",
    "fv": "viscous friction of joint {i} (tau = fv dq)",
    "fc": "Coulomb friction of joint {i} (tau = fc sign(dq))",
    "fo": "torque offset of joint {i}",
}


def parameter_names(n: int) -> tuple[str, ...]:
    """theta's entries by name: m1, mx1, zz1, ..., fv1, fc1, fo1, ..."""
    return tuple(f"{k}{i + 1}" for i in range(n) for k in RIGID) + tuple(
        f"{k}{i + 1}" for i in range(n) for k in FRICTION
    )


def parameter_kind(name: str) -> tuple[str, int]:
    """('mx', 2) for 'mx2'."""
    head = name.rstrip("0123456789")
    return head, int(name[len(head) :]) - 1


def parameter_symbols(n: int) -> sp.Matrix:
    """theta as symbols theta_<name> (distinct from the robot parameters the generated code reads)."""
    return sp.Matrix([sp.Symbol(f"theta_{name}", real=True) for name in parameter_names(n)])


def parameter_vector(robot: Robot) -> tuple[Fraction, ...]:
    """theta of a robot file, exact: its rigid-body values, fv = damping, fc = fo = 0."""
    out: list[Fraction] = []
    for link in robot.links:
        m, r, inertia = (Fraction(int(v.p), int(v.q)) for v in (link.mass, link.com, link.inertia))
        out += [m, m * r, inertia + m * r * r]
    for link in robot.links:
        out += [Fraction(int(link.damping.p), int(link.damping.q)), Fraction(0), Fraction(0)]
    return tuple(out)


def coulomb_sign(x: sp.Symbol) -> sp.Piecewise:
    """sign(x) with sign(0) = 0, as a Piecewise every target prints (and the NaN guard keeps NaN)."""
    return sp.Piecewise((sp.Integer(1), x > 0), (sp.Integer(-1), x < 0), (sp.Integer(0), True))


def _linear_jacobian(exprs: sp.Matrix, theta: sp.Matrix, p: RobotSymbols) -> sp.Matrix:
    """d exprs / d theta for expressions of the robot symbols that depend on link i's inertia only through
    m_i, m_i r_i and I_i + m_i r_i^2: the coefficients by differentiation (expanded sums: cheap), and the
    structure asserted by expanding the residual to 0."""
    n = p.n
    out = sp.zeros(exprs.rows, theta.rows)
    for row in range(exprs.rows):
        e = sp.expand(exprs[row])
        rebuilt = sp.Integer(0)
        for i in range(n):
            m, r, inertia = p.mass[i], p.com[i], p.inertia[i]
            d_m = e.diff(m)
            y_m, y_mx, y_zz = d_m.xreplace({r: 0}), d_m.diff(r).xreplace({r: 0}), e.diff(inertia)
            out[row, 3 * i], out[row, 3 * i + 1], out[row, 3 * i + 2] = y_m, y_mx, y_zz
            rebuilt += m * y_m + m * r * y_mx + (inertia + m * r**2) * y_zz
        _assert_equal_at_a_point(e, rebuilt, row)
    return out


def _assert_equal_at_a_point(e: sp.Expr, rebuilt: sp.Expr, row: int) -> None:
    """e == rebuilt at a fixed generic point (every symbol a distinct irrational-ish value, 30 digits): a
    structure other than the assumed one leaves a residual of the size of the terms (expanding the
    residual symbolically instead costs seconds for 5 links); tests/test_regressor.py checks it exactly."""
    syms = sorted(e.free_symbols | rebuilt.free_symbols, key=str)
    point = {s: sp.Float(1 + k / 7 + 1 / (k + 3) ** 0.5, 30) for k, s in enumerate(syms)}
    a, b = sp.N(e.xreplace(point), 30), sp.N(rebuilt.xreplace(point), 30)
    if abs(a - b) > sp.Float(1e-20) * (1 + abs(a)):
        raise AssertionError(f"row {row}: not linear in (m, m r, I + m r^2) of each link")


@dataclass(frozen=True)
class Regressors:
    theta: sp.Matrix  # 6n parameter symbols
    ddq: sp.Matrix  # joint-acceleration symbols
    torque: sp.Matrix  # Y (n x 6n): tau = Y theta
    momentum: sp.Matrix  # Yp (n x 6n): M dq = Yp theta
    momentum_rate: sp.Matrix  # Yh (n x 6n): C^T dq - g - tau_friction = Yh theta


def derive_regressors(m: sp.Matrix, c: sp.Matrix, g: sp.Matrix, q, dq, ddq, p: RobotSymbols) -> Regressors:
    """Y, Yp and Yh from the derived M, C, g (module doc)."""
    n = p.n
    theta = parameter_symbols(n)
    tau_rb = (m * ddq + c * dq + g).applyfunc(sp.expand)
    y = _linear_jacobian(tau_rb, theta, p)
    yp = _linear_jacobian((m * dq).applyfunc(sp.expand), theta, p)
    yh = _linear_jacobian((c.T * dq - g).applyfunc(sp.expand), theta, p)
    for i in range(n):
        for k, column in enumerate((dq[i], coulomb_sign(dq[i]), sp.Integer(1))):
            j = 3 * n + 3 * i + k
            y[i, j] = column
            yh[i, j] = -column
    return Regressors(theta, ddq, y, yp, yh)


# ----------------------------------------------------------------- base parameters


@dataclass(frozen=True)
class BaseParameters:
    pivots: tuple[int, ...]  # theta indices kept, in theta order
    names: tuple[str, ...]  # theta_b entries: the pivot parameter's name with an "R" when others fold in
    k: sp.Matrix  # nb x 6n, entries in the geometry symbols (lengths, g0)
    k_exact: tuple[tuple[Fraction, ...], ...]  # K at the robot file's geometry

    @property
    def count(self) -> int:
        return len(self.pivots)


def _column_order(n: int) -> list[int]:
    """zz of every link, then mx, then m, then friction: rref keeps the earliest independent columns."""
    order = [3 * i + 2 for i in range(n)] + [3 * i + 1 for i in range(n)] + [3 * i for i in range(n)]
    return order + list(range(3 * n, 6 * n))


def _coefficient_matrix(y: sp.Matrix, q, dq, ddq, values: dict | None) -> sp.Matrix:
    """Rows: (output row, monomial in s, c, dq, ddq, sign(dq)); columns: theta. c_i of degree <= 1."""
    n = len(q)
    s_sym = [sp.Symbol(f"_s{i}") for i in range(n)]
    c_sym = [sp.Symbol(f"_c{i}") for i in range(n)]
    sg_sym = [sp.Symbol(f"_sg{i}") for i in range(n)]
    trig = {sp.sin(q[i]): s_sym[i] for i in range(n)} | {sp.cos(q[i]): c_sym[i] for i in range(n)}
    signs = {coulomb_sign(dq[i]): sg_sym[i] for i in range(n)}
    gens = [*s_sym, *c_sym, *dq, *ddq, *sg_sym]
    rows: dict[tuple, dict[int, sp.Expr]] = {}
    for r in range(y.rows):
        for j in range(y.cols):
            e = y[r, j].xreplace(signs)
            if values is not None:
                e = e.xreplace(values)
            e = sp.expand(sp.expand_trig(e)).xreplace(trig)
            if e == 0:
                continue
            poly = sp.Poly(e, *gens)
            for monom, coeff in _reduce_pythagoras(poly, n).items():
                rows.setdefault((r, monom), {})[j] = rows.get((r, monom), {}).get(j, 0) + coeff
    keys = sorted(rows)
    out = sp.zeros(len(keys), y.cols)
    for a, key in enumerate(keys):
        for j, v in rows[key].items():
            out[a, j] = sp.expand(v)
    return out


def _reduce_pythagoras(poly: sp.Poly, n: int) -> dict[tuple, sp.Expr]:
    """The polynomial with every c_i^2 replaced by 1 - s_i^2 (canonical: c_i of degree 0 or 1)."""
    todo = list(poly.terms())
    out: dict[tuple, sp.Expr] = {}
    while todo:
        monom, coeff = todo.pop()
        for i in range(n):
            if monom[n + i] >= 2:  # c^e = c^(e-2) (1 - s^2)
                base = list(monom)
                base[n + i] -= 2
                todo.append((tuple(base), coeff))
                base[i] += 2
                todo.append((tuple(base), -coeff))
                break
        else:
            out[monom] = out.get(monom, 0) + coeff
    return {k: v for k, v in out.items() if sp.expand(v) != 0}


def _rref(a: sp.Matrix, order: list[int]) -> tuple[list[int], sp.Matrix]:
    """Pivot columns (as indices of a) and the rref rows, over the exact field of a's entries."""
    dm = DomainMatrix.from_Matrix(a[:, order])
    dm = dm.convert_to(dm.domain.get_field())
    reduced, pivots = dm.rref()
    return [order[p] for p in pivots], reduced.to_Matrix()[: len(pivots), :]


def base_parameters(reg: Regressors, q, dq, p: RobotSymbols, values: dict) -> BaseParameters:
    """The identifiable combinations theta_b = K theta of one robot (module doc)."""
    n = p.n
    order = _column_order(n)
    numeric = _rref(_coefficient_matrix(reg.torque, q, dq, reg.ddq, values), order)
    pivots, reduced = _rref(_coefficient_matrix(reg.torque, q, dq, reg.ddq, None), order)
    if sorted(pivots) != sorted(numeric[0]):
        pivots, reduced = numeric  # this robot's values are special (e.g. g0 = 0): its own exact K, in numbers
    pos = {col: a for a, col in enumerate(order)}
    kept = sorted(pivots)
    names = parameter_names(n)
    k = sp.zeros(len(kept), 6 * n)
    for b, col in enumerate(kept):
        row = pivots.index(col)
        for j in range(6 * n):
            k[b, j] = sp.factor(reduced[row, pos[j]])
    base_names = tuple(
        names[col] + ("R" if any(k[b, j] != 0 for j in range(6 * n) if j != col) else "") for b, col in enumerate(kept)
    )
    k_exact = tuple(
        tuple(Fraction(int(v.p), int(v.q)) for v in (sp.nsimplify(k[b, j].xreplace(values)) for j in range(6 * n)))
        for b in range(len(kept))
    )
    return BaseParameters(tuple(kept), base_names, k, k_exact)


def base_expression_text(base: BaseParameters, names: tuple[str, ...], b: int) -> str:
    """theta_b[b] as text in theta's order, e.g. 'zz1 + l1**2*m2 + l1**2*m3' (lengths as symbols)."""
    k = base.k
    return " + ".join(names[j] if k[b, j] == 1 else f"{k[b, j]}*{names[j]}" for j in range(len(names)) if k[b, j] != 0)
