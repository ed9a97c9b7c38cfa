"""The symbolic model of a spatial serial chain, by the recursive algorithms.

Every quantity is a straight-line Program of named scalars (program.py), written
in body coordinates as the numeric algorithms are:

- kinematics: each body's rotation E_i in its parent (URDF origin times the joint
  rotation), its pose in the base frame, the tool pose and the geometric Jacobian
  (rows v then omega, at the tool point, in the base frame and in the tool frame);
- the recursive Newton-Euler algorithm (RNEA) over the inertial parameters of each
  body about its own origin (m, first moment h = m c, I_o = I_c - m [c]x^2), which
  are linear, so the params build stays exact, regrouped first (regroup.py: what a
  joint's motion cannot see of its body moved to the parent, which leaves exact
  zeros and the same dynamics): tau(q, dq, ddq), g(q) = tau(q, 0, 0),
  C(q, dq) dq = tau(q, dq, 0) without gravity;
- the composite-rigid-body algorithm (CRBA) for M(q), over the same parameters;
- the Coriolis matrix of the Christoffel symbols, C = 1/2 (Mdot + A - A^T) with
  A = d(M dq)/dq, from the forward-mode partials dM/dq_j of the CRBA program (so
  Mdot - 2C is skew by construction, never by differentiating an expanded M);
- J dot (d/dt of the base-frame Jacobian, forward mode along dq) and J dot dq;
- forward dynamics by an unrolled LDL^T of M (linalg.py);
- then the control concepts and laws and the observer (control.py).

Gravity acts along -z of the base frame with magnitude g0 (a parameter).
"""

from __future__ import annotations

import time

import sympy as sp

from ..symbols import vector
from . import linalg
from .chain import PRISMATIC, Chain
from .control import derive_control
from .model import ChainSymbols, SpatialModel
from .program import Program
from .quaternion import rotation_to_quaternion
from .regroup import origin_shift, regroup

ZERO3 = (sp.Integer(0),) * 3


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _scale(k, a):
    return tuple(k * x for x in a)


def _spin_matrix(w, dw):
    """U = [dw]x + [w]x[w]x (row-major 9): U r = dw x r + w x (w x r) for every r, six products of w shared."""
    wx, wy, wz = w
    xy, xz, yz, xx, yy, zz = wx * wy, wx * wz, wy * wz, wx * wx, wy * wy, wz * wz
    return (
        -(yy + zz), xy - dw[2], xz + dw[1],
        xy + dw[2], -(xx + zz), yz - dw[0],
        xz - dw[1], yz + dw[0], -(xx + yy),
    )  # fmt: skip


def _mat_vec(m, v):
    """m (3 x 3, row-major sequence of 9) times v."""
    return tuple(m[3 * r] * v[0] + m[3 * r + 1] * v[1] + m[3 * r + 2] * v[2] for r in range(3))


def _mat_t_vec(m, v):
    """m^T v."""
    return tuple(m[r] * v[0] + m[3 + r] * v[1] + m[6 + r] * v[2] for r in range(3))


def _mat_mat(a, b):
    return tuple(
        sum((a[3 * r + k] * b[3 * k + c] for k in range(3)), sp.Integer(0)) for r in range(3) for c in range(3)
    )


def _as_printed(values) -> tuple:
    """Constants whose double is exactly 0, 1 or -1 become that integer.

    sin(1.57079632679) (the UR5's pi/2) is 1 - 1.2e-23: its double is 1.0, so the
    code computes the same either way, but as an integer it folds away instead of
    printing a multiplication by 1.0.
    """
    out = []
    for x in values:
        if x.is_number and not x.is_Integer and float(x) in (0.0, 1.0, -1.0):
            x = sp.Integer(int(float(x)))
        out.append(x)
    return tuple(out)


class _Derivation:
    def __init__(self, chain: Chain):
        self.chain = chain
        n = chain.dof
        self.n = n
        self.p = ChainSymbols.for_dof(n)
        self.q, self.dq, self.ddq, self.tau = (vector(x, n) for x in ("q", "dq", "ddq", "tau"))
        self.prog = Program()
        self.prismatic = [j.kind == PRISMATIC for j in chain.joints]
        self.axis = [tuple(j.axis) for j in chain.joints]
        self._kinematics()
        self._inertial()

    # ----------------------------------------------------------- kinematics

    def _kinematics(self):
        pr, chain = self.prog, self.chain
        self.rot, self.offset = [], []  # E_i (body i in its parent), p_i (its origin in the parent)
        for i, joint in enumerate(chain.joints):
            r_o, p_o, a = _as_printed(joint.origin.rotation), _as_printed(joint.origin.translation), self.axis[i]
            if self.prismatic[i]:
                rot = tuple(r_o)
                p = _add(p_o, _scale(self.q[i], _mat_vec(r_o, a)))
            else:
                s, c = pr.trig(self.q[i])
                k = (0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0)  # [a]x
                joint_rot = tuple(
                    (c if r == col else 0) + s * k[3 * r + col] + (1 - c) * a[r] * a[col]
                    for r in range(3)
                    for col in range(3)
                )
                rot = _mat_mat(r_o, joint_rot)
                p = tuple(p_o)
            self.rot.append(tuple(pr.vector(sp.expand(x) for x in rot)))
            self.offset.append(tuple(pr.vector(sp.expand(x) for x in p)))
        # Base-frame poses of every body, then of the tool.
        world_r = [None] * self.n
        world_p = [None] * self.n
        r_prev, p_prev = None, ZERO3
        for i in range(self.n):
            if r_prev is None:
                world_r[i], world_p[i] = self.rot[i], self.offset[i]
            else:
                world_r[i] = tuple(pr.vector(sp.expand(x) for x in _mat_mat(r_prev, self.rot[i])))
                world_p[i] = tuple(pr.vector(sp.expand(x) for x in _add(p_prev, _mat_vec(r_prev, self.offset[i]))))
            r_prev, p_prev = world_r[i], world_p[i]
        tool_rot, tool_pos = _as_printed(chain.tool.rotation), _as_printed(chain.tool.translation)
        self.tool_r = tuple(pr.vector(sp.expand(x) for x in _mat_mat(world_r[-1], tool_rot)))
        self.tool_p = tuple(pr.vector(sp.expand(x) for x in _add(world_p[-1], _mat_vec(world_r[-1], tool_pos))))
        self.world_r, self.world_p = world_r, world_p

    def jacobian_world(self) -> sp.Matrix:
        """6 x n, rows [v; omega] of the tool point, in the base frame."""
        pr = self.prog
        cols = []
        for i in range(self.n):
            z = tuple(pr.vector(sp.expand(x) for x in _mat_vec(self.world_r[i], self.axis[i])))
            if self.prismatic[i]:
                cols.append(z + ZERO3)
            else:
                arm = tuple(pr.vector(t - o for t, o in zip(self.tool_p, self.world_p[i])))
                cols.append(tuple(pr.vector(sp.expand(x) for x in _cross(z, arm))) + z)
        return sp.Matrix(6, self.n, lambda r, c: cols[c][r])

    def jacobian_tool(self, j_world: sp.Matrix) -> sp.Matrix:
        """6 x n in the tool frame: blockdiag(R^T, R^T) J."""
        pr, rt = self.prog, self.tool_r
        out = sp.zeros(6, self.n)
        for c in range(self.n):
            v = _mat_t_vec(rt, tuple(j_world[:3, c]))
            w = _mat_t_vec(rt, tuple(j_world[3:, c]))
            for r, x in enumerate(v + w):
                out[r, c] = pr.name(sp.expand(x))
        return out

    # ------------------------------------------------------------- inertia

    def _inertial(self):
        """m, h = m c and I_o = I_c + m (|c|^2 1 - c c^T) of each body about its origin, regrouped (regroup.py)."""
        pr, p = self.prog, self.p
        own = []
        for i in range(self.n):
            m, c = p.mass[i], p.com[i]
            xx, xy, xz, yy, yz, zz = p.inertia[i]
            ic = (xx, xy, xz, xy, yy, yz, xz, yz, zz)
            cc = c[0] ** 2 + c[1] ** 2 + c[2] ** 2
            io = tuple(
                sp.expand(ic[3 * r + k] + m * ((cc if r == k else 0) - c[r] * c[k])) for r in range(3) for k in range(3)
            )
            own.append((m, tuple(m * x for x in c), io))
        origins = [(_as_printed(j.origin.rotation), _as_printed(j.origin.translation)) for j in self.chain.joints]
        bodies = regroup(self.chain, origins, own)
        self.mass = [pr.name(m) for m, _, _ in bodies]
        self.h = [tuple(pr.vector(h)) for _, h, _ in bodies]
        self.i_o = [tuple(pr.vector(io)) for _, _, io in bodies]

    # ---------------------------------------------------------------- RNEA

    def rnea(self, dq, ddq, gravity: bool) -> sp.Matrix:
        """tau = M ddq + C dq + g (g only if ``gravity``); dq, ddq may be zeros."""
        pr, n = self.prog, self.n
        zero = sp.Integer(0)
        w, dw, dv = ZERO3, ZERO3, (zero, zero, self.p.gravity if gravity else zero)
        u = (zero,) * 9
        forces = []
        for i in range(n):
            e, p, a = self.rot[i], self.offset[i], self.axis[i]
            # Velocity and acceleration of the parent's origin moved to joint i's origin, then rotated in.
            dv_at = _add(dv, _mat_vec(u, p))  # u: the parent's [dw]x + [w]x[w]x
            w_in = _mat_t_vec(e, w)
            dw_in = _mat_t_vec(e, dw)
            dv_in = _mat_t_vec(e, dv_at)
            if self.prismatic[i]:
                w_i, dw_i = w_in, dw_in
                dv_i = _add(_add(dv_in, _scale(2 * dq[i], _cross(w_in, a))), _scale(ddq[i], a))
            else:
                w_i = _add(w_in, _scale(dq[i], a))
                dw_i = _add(_add(dw_in, _scale(ddq[i], a)), _cross(w_in, _scale(dq[i], a)))
                dv_i = dv_in
            w = tuple(pr.vector(sp.expand(x) for x in w_i))
            dw = tuple(pr.vector(sp.expand(x) for x in dw_i))
            dv = tuple(pr.vector(sp.expand(x) for x in dv_i))
            m, h, io = self.mass[i], self.h[i], self.i_o[i]
            # One U per body serves its own force (U h = dw x h + w x (w x h)) and its child's origin (U p).
            u = tuple(pr.vector(sp.expand(x) for x in _spin_matrix(w, dw)))
            f = _add(_scale(m, dv), _mat_vec(u, h))
            iw = tuple(pr.vector(sp.expand(x) for x in _mat_vec(io, w)))
            nm = _add(_add(_mat_vec(io, dw), _cross(w, iw)), _cross(h, dv))
            forces.append((tuple(pr.vector(sp.expand(x) for x in f)), tuple(pr.vector(sp.expand(x) for x in nm))))
        tau = [zero] * n
        f_next = n_next = None
        for i in reversed(range(n)):
            f, nm = forces[i]
            if f_next is not None:
                e, p = self.rot[i + 1], self.offset[i + 1]
                ef = _mat_vec(e, f_next)
                ef = tuple(pr.vector(sp.expand(x) for x in ef))
                f = _add(f, ef)
                nm = _add(_add(nm, _mat_vec(e, n_next)), _cross(p, ef))
            f_next = tuple(pr.vector(sp.expand(x) for x in f))
            n_next = tuple(pr.vector(sp.expand(x) for x in nm))
            a = self.axis[i]
            tau[i] = pr.name(sp.expand(_dot(a, f_next if self.prismatic[i] else n_next)))
        return sp.Matrix(tau)

    # ---------------------------------------------------------------- CRBA

    def crba(self) -> sp.Matrix:
        pr, n = self.prog, self.n
        mc: list = [None] * n
        hc: list = [None] * n
        ic: list = [None] * n
        for i in reversed(range(n)):
            m, h, io = self.mass[i], self.h[i], self.i_o[i]
            if i + 1 < n:
                e, p = self.rot[i + 1], self.offset[i + 1]
                mch, hch, ich = mc[i + 1], hc[i + 1], ic[i + 1]
                eh = tuple(pr.vector(sp.expand(x) for x in _mat_vec(e, hch)))
                ei = tuple(pr.vector(sp.expand(x) for x in _mat_mat(e, ich)))
                # E I E^T is symmetric: each off-diagonal pair computed once.
                eie_upper = {
                    (r, k): sum((ei[3 * r + j] * e[3 * k + j] for j in range(3)), sp.Integer(0))
                    for r in range(3)
                    for k in range(r, 3)
                }
                eie = tuple(eie_upper[(min(r, k), max(r, k))] for r in range(3) for k in range(3))
                # I' = E I E^T - [Eh]x[p]x - [p]x[Eh]x - m [p]x^2 (regroup.origin_shift).
                m = pr.name(m + mch)
                h = _add(h, _add(eh, _scale(mch, p)))
                io = _add(io, _add(eie, origin_shift(p, eh, mch)))
            mc[i] = m
            hc[i] = tuple(pr.vector(sp.expand(x) for x in h))
            ic[i] = tuple(pr.vector(sp.expand(x) for x in io))
        out = sp.zeros(n, n)
        for i in range(n):
            a = self.axis[i]
            if self.prismatic[i]:
                f, nm = _scale(mc[i], a), _cross(hc[i], a)
            else:
                f, nm = _cross(a, hc[i]), _mat_vec(ic[i], a)
            f = tuple(pr.vector(sp.expand(x) for x in f))
            nm = tuple(pr.vector(sp.expand(x) for x in nm))
            for j in reversed(range(i + 1)):
                if j < i:
                    e, p = self.rot[j + 1], self.offset[j + 1]
                    f = tuple(pr.vector(sp.expand(x) for x in _mat_vec(e, f)))
                    nm = tuple(pr.vector(sp.expand(x) for x in _add(_mat_vec(e, nm), _cross(p, f))))
                aj = self.axis[j]
                out[j, i] = out[i, j] = pr.name(sp.expand(_dot(aj, f if self.prismatic[j] else nm)))
        return out

    # ------------------------------------------------------ derived matrices

    def partials(self, m: sp.Matrix) -> list[sp.Matrix]:
        """dM/dq_j for every j, by forward mode over M's program."""
        n, out = self.n, []
        flat = list(m)
        for j in range(n):
            d = self.prog.tangent({self.q[j]: sp.Integer(1)}, flat)
            out.append(sp.Matrix(n, n, d))
        return out

    def coriolis_matrix(self, dm: list[sp.Matrix]) -> sp.Matrix:
        """C_kl = sum_j 1/2 (dM_kl/dq_j + dM_kj/dq_l - dM_jl/dq_k) dq_j (Christoffel symbols of M), as
        C = 1/2 (Mdot + A - A^T) with Mdot = sum_j dM/dq_j dq_j and A_kl = (dM/dq_l dq)_k, each sum once."""
        pr, n, dq = self.prog, self.n, self.dq
        zero = sp.Integer(0)
        mdot = {}
        for k in range(n):
            for c in range(k, n):
                mdot[k, c] = mdot[c, k] = pr.name(sp.expand(sum((dm[j][k, c] * dq[j] for j in range(n)), zero)))
        a = {
            (k, c): pr.name(sp.expand(sum((dm[c][k, j] * dq[j] for j in range(n)), zero)))
            for k in range(n)
            for c in range(n)
        }
        half = sp.Rational(1, 2)
        return sp.Matrix(n, n, lambda k, c: pr.name(sp.expand(half * (mdot[k, c] + a[k, c] - a[c, k]))))

    def time_derivative(self, m: sp.Matrix) -> sp.Matrix:
        """d/dt along dq, forward mode."""
        d = self.prog.tangent(dict(zip(self.q, self.dq)), list(m))
        return sp.Matrix(m.rows, m.cols, d)


def derive_spatial(chain: Chain, log=None) -> SpatialModel:
    """Every expression of a spatial chain, as names of one program; log(stage, seconds)."""
    timings: list[tuple[str, float]] = []

    def timed(name, t0):
        dt = time.perf_counter() - t0
        timings.append((name, dt))
        if log:
            log(name, dt)

    t0 = time.perf_counter()
    d = _Derivation(chain)
    zero = sp.zeros(d.n, 1)
    e: dict[str, sp.Matrix] = {}
    e["position"] = sp.Matrix(d.tool_p)
    e["rotation"] = sp.Matrix(3, 3, list(d.tool_r))
    e["quaternion"] = sp.Matrix(rotation_to_quaternion(d.prog, e["rotation"]))
    e["jacobian"] = d.jacobian_world()
    e["jacobian_tool"] = d.jacobian_tool(e["jacobian"])
    timed("kinematics", t0)
    t0 = time.perf_counter()
    e["jacobian_dot"] = d.time_derivative(e["jacobian"])
    e["jacobian_dot_times_dq"] = sp.Matrix(
        [
            d.prog.name(sp.expand(sum((e["jacobian_dot"][r, c] * d.dq[c] for c in range(d.n)), sp.Integer(0))))
            for r in range(6)
        ]
    )
    timed("jacobian dot", t0)
    t0 = time.perf_counter()
    e["gravity_torque"] = d.rnea(zero, zero, gravity=True)
    e["coriolis_torque"] = d.rnea(d.dq, zero, gravity=False)
    e["inverse_dynamics"] = d.rnea(d.dq, d.ddq, gravity=True)
    timed("rnea", t0)
    t0 = time.perf_counter()
    e["mass_matrix"] = d.crba()
    e["momentum"] = sp.Matrix([d.prog.name(sp.expand((e["mass_matrix"][r, :] * d.dq)[0])) for r in range(d.n)])
    timed("crba", t0)
    t0 = time.perf_counter()
    dm = d.partials(e["mass_matrix"])
    e["coriolis_matrix"] = d.coriolis_matrix(dm)
    timed("coriolis matrix", t0)
    t0 = time.perf_counter()
    rhs = sp.Matrix([d.prog.name(d.tau[i] - e["coriolis_torque"][i] - e["gravity_torque"][i]) for i in range(d.n)])
    e["forward_dynamics"] = linalg.LDL(d.prog, e["mass_matrix"]).solve(rhs)
    timed("forward dynamics", t0)
    model = SpatialModel(chain, d.p, d.q, d.dq, d.ddq, d.tau, d.prog, e, timings)
    t0 = time.perf_counter()
    model.gains = derive_control(model)
    timed("control", t0)
    return model
