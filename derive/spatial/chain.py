"""A spatial serial chain: the joints from a base to a tip, each moving one rigid body.

The input format's reader (derive/urdf.py) builds it; the recursive derivation
(derive/spatial/derivation.py) reads it. Every number is an exact SymPy number:
rationals from the decimals as written, and the entries of rotations built from
them (cos and sin of an angle that is, to double rounding, a multiple of pi/2 are
exact 0 and +-1; any other angle's are 40-digit rationals).

Frames (URDF's): body i's frame is the child frame of joint i. Joint i sits at
``origin`` in body i-1's frame (body 0 is the base), and rotates (revolute) or
slides (prismatic) about or along ``axis``, a unit vector in its own frame, by q_i.
Inertial data are about each body's centre of mass, in its frame's axes, as URDF
gives them after any fixed links are merged in.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_KINDS = (REVOLUTE, PRISMATIC)


@dataclass(frozen=True)
class Pose:
    """A rigid transform: ``rotation`` (row-major 3 x 3, exact) and ``translation`` (3)."""

    rotation: tuple[sp.Expr, ...]
    translation: tuple[sp.Expr, ...]

    @classmethod
    def identity(cls) -> Pose:
        one, zero = sp.Integer(1), sp.Integer(0)
        return cls((one, zero, zero, zero, one, zero, zero, zero, one), (zero, zero, zero))

    def matrix(self) -> sp.Matrix:
        return sp.Matrix(3, 3, list(self.rotation))

    def vector(self) -> sp.Matrix:
        return sp.Matrix(list(self.translation))

    def compose(self, other: Pose) -> Pose:
        """self * other: other's frame given in self's."""
        r = self.matrix() * other.matrix()
        p = self.matrix() * other.vector() + self.vector()
        return Pose(tuple(r), tuple(p))


@dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass (m, in the body frame) and the inertia tensor about it
    (kg m^2: ixx, ixy, ixz, iyy, iyz, izz, in the body frame's axes)."""

    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr, sp.Expr, sp.Expr]

    def tensor(self) -> sp.Matrix:
        xx, xy, xz, yy, yz, zz = self.inertia
        return sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


@dataclass(frozen=True)
class Joint:
    name: str  # as in the file
    kind: str  # REVOLUTE (URDF revolute and continuous) or PRISMATIC
    origin: Pose  # the joint frame in the parent body's frame (at q = 0)
    axis: tuple[sp.Expr, sp.Expr, sp.Expr]  # unit, exact, in the joint frame
    damping: sp.Expr  # URDF <dynamics damping> (N m s/rad or N s/m), 0 when absent
    friction: sp.Expr  # URDF <dynamics friction> (Coulomb, N m or N), 0 when absent
    lower: sp.Expr | None = None  # <limit>, when given
    upper: sp.Expr | None = None
    effort: sp.Expr | None = None
    velocity: sp.Expr | None = None


@dataclass(frozen=True)
class Chain:
    """The joints from the base link to the tip link, and the body each one moves."""

    name: str  # C identifier: prefix of the generated code (the URDF robot name unless given)
    source: str  # the file as given
    base: str  # base link name
    tip: str  # tip link name
    joints: tuple[Joint, ...]
    bodies: tuple[Inertial, ...]  # bodies[i] moves with joints[i], fixed descendants merged in
    tool: Pose  # the tool frame in the tip body's frame (identity unless a tool offset is given)
    gravity: sp.Expr  # magnitude (m/s^2), acting along -z of the base frame
    links: tuple[str, ...] = ()  # bodies[i]'s link name (the moving link; merged fixed links not listed)
    merged: tuple[tuple[str, ...], ...] = ()  # per body, the fixed links merged into it
    locked: tuple[str, ...] = ()  # joints off the chain held at 0 and merged (named by the user)

    @property
    def dof(self) -> int:
        return len(self.joints)
