"""The symbols every derivation shares: state, robot parameters and gains.

All symbols are real; lengths, masses and gravity are positive, which lets
SymPy fold |l1 l2| and sqrt(l^2) without case splits.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .robot import Robot


def vector(name: str, n: int, **assumptions) -> sp.Matrix:
    """Column vector of symbols name1..namen."""
    return sp.Matrix([sp.Symbol(f"{name}{i + 1}", real=True, **assumptions) for i in range(n)])


def matrix(name: str, rows: int, cols: int, symmetric: bool = False) -> sp.Matrix:
    """rows x cols matrix of symbols name_i_j (1-based); symmetric shares i<=j."""

    def entry(i, j):
        if symmetric and i > j:
            i, j = j, i
        return sp.Symbol(f"{name}_{i + 1}_{j + 1}", real=True)

    return sp.Matrix(rows, cols, entry)


@dataclass(frozen=True)
class RobotSymbols:
    """Symbolic robot parameters of an n-link planar arm."""

    n: int
    length: tuple[sp.Symbol, ...]
    mass: tuple[sp.Symbol, ...]
    com: tuple[sp.Symbol, ...]
    inertia: tuple[sp.Symbol, ...]
    gravity: sp.Symbol

    @classmethod
    def for_dof(cls, n: int) -> RobotSymbols:
        pos = dict(real=True, positive=True)
        return cls(
            n=n,
            length=tuple(sp.Symbol(f"l{i + 1}", **pos) for i in range(n)),
            mass=tuple(sp.Symbol(f"m{i + 1}", **pos) for i in range(n)),
            com=tuple(sp.Symbol(f"r{i + 1}", real=True, nonnegative=True) for i in range(n)),
            inertia=tuple(sp.Symbol(f"I{i + 1}", real=True, nonnegative=True) for i in range(n)),
            gravity=sp.Symbol("g0", real=True, nonnegative=True),
        )

    def ordered(self) -> list[sp.Symbol]:
        """Parameters in their storage order: l, m, r, I per link, then g0."""
        out: list[sp.Symbol] = []
        for group in (self.length, self.mass, self.com, self.inertia):
            out.extend(group)
        out.append(self.gravity)
        return out

    def values(self, robot: Robot) -> dict[sp.Symbol, sp.Rational]:
        """Exact numeric substitution from a robot file (a separate step)."""
        if robot.dof != self.n:
            raise ValueError(f"robot {robot.name} has {robot.dof} links, symbols are for {self.n}")
        subs = {self.gravity: robot.gravity}
        for i, link in enumerate(robot.links):
            subs[self.length[i]] = link.length
            subs[self.mass[i]] = link.mass
            subs[self.com[i]] = link.com
            subs[self.inertia[i]] = link.inertia
        return subs


@dataclass(frozen=True)
class State:
    """Joint-space state symbols: q, dq (q dot), ddq, tau."""

    q: sp.Matrix
    dq: sp.Matrix
    ddq: sp.Matrix
    tau: sp.Matrix

    @classmethod
    def for_dof(cls, n: int) -> State:
        return cls(q=vector("q", n), dq=vector("dq", n), ddq=vector("ddq", n), tau=vector("tau", n))
