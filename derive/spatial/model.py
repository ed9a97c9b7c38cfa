"""The data of a spatial chain's derivation: the symbols it reads and the named outputs it writes.

derivation.py fills a SpatialModel (kinematics and dynamics, then control.py's concepts and laws into the
same Program); spec.py reads it. ChainSymbols are the params struct's inputs, SpatialGains the laws' and
the observer's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from ..symbols import matrix, vector
from .chain import Chain
from .program import Program

TASK = 6  # rows of the task: [v; omega]


@dataclass(frozen=True)
class ChainSymbols:
    """The inertial parameters of each body (params struct fields) and g0."""

    n: int
    mass: tuple[sp.Symbol, ...]
    com: tuple[tuple[sp.Symbol, sp.Symbol, sp.Symbol], ...]
    inertia: tuple[tuple[sp.Symbol, ...], ...]  # ixx, ixy, ixz, iyy, iyz, izz about the com
    gravity: sp.Symbol

    @classmethod
    def for_dof(cls, n: int) -> ChainSymbols:
        real = dict(real=True)
        return cls(
            n=n,
            mass=tuple(sp.Symbol(f"m{i + 1}", positive=True) for i in range(n)),
            com=tuple(tuple(sp.Symbol(f"c{a}{i + 1}", **real) for a in "xyz") for i in range(n)),
            inertia=tuple(
                tuple(sp.Symbol(f"I{a}{i + 1}", **real) for a in ("xx", "xy", "xz", "yy", "yz", "zz")) for i in range(n)
            ),
            gravity=sp.Symbol("g0", real=True, nonnegative=True),
        )

    def values(self, chain: Chain) -> dict[sp.Symbol, sp.Expr]:
        subs: dict[sp.Symbol, sp.Expr] = {self.gravity: chain.gravity}
        for i, body in enumerate(chain.bodies):
            subs[self.mass[i]] = body.mass
            subs.update(zip(self.com[i], body.com))
            subs.update(zip(self.inertia[i], body.inertia))
        return subs


@dataclass
class SpatialModel:
    """Outputs as names of one Program; ``program.definitions`` holds them all."""

    chain: Chain
    params: ChainSymbols
    q: sp.Matrix
    dq: sp.Matrix
    ddq: sp.Matrix
    tau: sp.Matrix
    program: Program
    expr: dict[str, sp.Matrix] = field(default_factory=dict)
    timings: list[tuple[str, float]] = field(default_factory=list)
    gains: SpatialGains | None = None  # inputs of the control laws and the observer (control.py)

    @property
    def n(self) -> int:
        return self.chain.dof


@dataclass(frozen=True)
class SpatialGains:
    q_d: sp.Matrix
    k_p: sp.Matrix
    k_d: sp.Matrix
    x_d: sp.Matrix  # target position (3)
    r_d: sp.Matrix  # target orientation (3 x 3)
    k_t: sp.Matrix  # 6 x 6 task stiffness, rows/cols [position; orientation]
    d_t: sp.Matrix  # 6 x 6 task damping
    d_null: sp.Matrix
    k_s: sp.Symbol
    m_threshold: sp.Symbol
    eps: sp.Symbol
    lam: sp.Symbol
    k_i: sp.Matrix
    dt: sp.Symbol
    b: sp.Matrix  # joint viscous friction the operational-space law compensates
    sigma: sp.Matrix
    tau_hat: sp.Matrix

    @classmethod
    def for_dof(cls, n: int) -> SpatialGains:
        scalar = dict(real=True, nonnegative=True)
        return cls(
            q_d=vector("q_d", n),
            k_p=matrix("K_p", n, n),
            k_d=matrix("K_d", n, n),
            x_d=vector("x_d", 3),
            r_d=matrix("R_d", 3, 3),
            k_t=matrix("K", TASK, TASK),
            d_t=matrix("D", TASK, TASK),
            d_null=matrix("D_null", n, n),
            k_s=sp.Symbol("k_s", **scalar),
            m_threshold=sp.Symbol("m_threshold", **scalar),
            eps=sp.Symbol("eps", **scalar),
            lam=sp.Symbol("lam", **scalar),
            k_i=matrix("K_I", n, n),
            dt=sp.Symbol("dt", **scalar),
            b=vector("b", n, nonnegative=True),
            sigma=vector("sigma", n),
            tau_hat=vector("tau_hat", n),
        )
