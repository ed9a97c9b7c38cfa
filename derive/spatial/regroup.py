"""Equivalent inertial parameters: what a joint's motion cannot see of its body, moved to the parent body.

Each body's inertial parameters about its own origin (m, first moment h = m c, I_o) enter the kinetic
and potential energy linearly, so a body's parameters can be split into parts and each part attached
to any body that moves it the same way. A part that is unchanged by its own joint's motion moves with
the parent exactly as with the body, and is moved there (the regrouping behind the base inertial
parameters; Khalil and Dombre, Modeling, Identification and Control of Robots, ch. 12):

- revolute joint about a (through the body's origin): the mass at the origin, the first moment along
  a, and an inertia lam (1 - a a^T), which a rotation about a leaves as it is (lam chosen to zero a
  diagonal entry when a is a coordinate axis);
- prismatic joint along a: the whole inertia I_o (the body does not rotate relative to its parent, and
  an inertia with no mass and no first moment is the same about every point).

Going from the tip to the base, each body's movable part, with what it received, is moved into its
parent through the joint's origin. What reaches the fixed base is dropped, and of the first body only
what its joint's motion sees remains (revolute: a a^T I a a^T, and h only where gravity is not along
the axis; prismatic: the mass).

The Lagrangian is unchanged (the potential energy up to a constant), so M(q), C, g and tau are the
same functions; the parameters are not a physical body's (a body may keep no mass), and body-level
forces differ. The zeros this leaves are exact, and they fold away in every build.
"""

from __future__ import annotations

import sympy as sp

from .chain import PRISMATIC, Chain

Inertial3 = tuple[sp.Expr, tuple[sp.Expr, ...], tuple[sp.Expr, ...]]  # m, h (3), I_o (row-major 9)

_ZERO = sp.Integer(0)


def _is_zero(x) -> bool:
    return sp.sympify(x).is_zero is True  # a Float 0.0 too (it is != 0 in SymPy)


def _coordinate_axis(a) -> int | None:
    """k if a is +-e_k, else None."""
    nonzero = [k for k in range(3) if not _is_zero(a[k])]
    return nonzero[0] if len(nonzero) == 1 else None


def origin_shift(p, rh, m) -> tuple:
    """-[Rh]x[p]x - [p]x[Rh]x - m [p]x^2 (row-major 9): what moving (m, Rh), given about a point, by p adds
    to the inertia about the new origin ([a]x[b]x = b a^T - (a.b) 1). The CRBA's composite step uses it too."""
    rhp = sum((rh[k] * p[k] for k in range(3)), _ZERO)
    pp = sum((x * x for x in p), _ZERO)
    return tuple(
        -(p[k] * rh[c] - (rhp if k == c else 0))
        - (rh[k] * p[c] - (rhp if k == c else 0))
        - m * (p[k] * p[c] - (pp if k == c else 0))
        for k in range(3)
        for c in range(3)
    )


def _moved_into_parent(r, p, part: Inertial3) -> Inertial3:
    """(m, h, I_o) given in the joint frame, about its origin, expressed in the parent's frame about its origin:
    I' = R I R^T + origin_shift(p, R h, m), h' = R h + m p."""
    m, h, i_o = part
    rh = tuple(sum((r[3 * k + j] * h[j] for j in range(3)), _ZERO) for k in range(3))
    ri = [sum((r[3 * k + j] * i_o[3 * j + c] for j in range(3)), _ZERO) for k in range(3) for c in range(3)]
    rir = [sum((ri[3 * k + j] * r[3 * c + j] for j in range(3)), _ZERO) for k in range(3) for c in range(3)]
    i_out = tuple(sp.expand(x + y) for x, y in zip(rir, origin_shift(p, rh, m)))
    return m, tuple(sp.expand(rh[k] + m * p[k]) for k in range(3)), i_out


def regroup(chain: Chain, origins: list[tuple[tuple, tuple]], bodies: list[Inertial3]) -> list[Inertial3]:
    """The equivalent parameters of every body (same order), from each body's own (m, h, I_o);
    origins[i] is joint i's (rotation, translation) in its parent as the kinematics uses them."""
    out = [(m, tuple(h), tuple(i_o)) for m, h, i_o in bodies]
    for i in reversed(range(chain.dof)):
        joint = chain.joints[i]
        a = tuple(joint.axis)
        m, h, i_o = out[i]
        if joint.kind == PRISMATIC:
            kept: Inertial3 = (m, h, (_ZERO,) * 9)
            moved: Inertial3 = (_ZERO, (_ZERO,) * 3, i_o)
        else:
            along = sp.expand(sum((h[k] * a[k] for k in range(3)), _ZERO))
            k_axis = _coordinate_axis(a)
            # lam (1 - a a^T) for a = +-e_k: lam on the two other diagonal entries; lam = the first of them.
            lam = _ZERO if k_axis is None else i_o[4 * min(j for j in range(3) if j != k_axis)]
            symmetric = tuple(lam * ((1 if r == c else 0) - a[r] * a[c]) for r in range(3) for c in range(3))
            kept = (
                _ZERO,
                tuple(sp.expand(h[k] - along * a[k]) for k in range(3)),
                tuple(sp.expand(x - y) for x, y in zip(i_o, symmetric)),
            )
            moved = (m, tuple(along * a[k] for k in range(3)), symmetric)
        if i == 0:
            out[0] = _first_body(chain, origins[0][0], kept)
            continue
        out[i] = kept
        pm, ph, pi = out[i - 1]
        mm, mh, mi = _moved_into_parent(*origins[i], moved)
        out[i - 1] = (
            sp.expand(pm + mm),
            tuple(sp.expand(x + y) for x, y in zip(ph, mh)),
            tuple(sp.expand(x + y) for x, y in zip(pi, mi)),
        )
    return out


def _first_body(chain: Chain, r, kept: Inertial3) -> Inertial3:
    """The first body of a fixed base: of a revolute joint only a^T I a about the axis and, where gravity
    (base -z) is not along the axis, the first moment across it; of a prismatic one (which never rotates)
    only the mass."""
    joint = chain.joints[0]
    m, h, i_o = kept
    if joint.kind == PRISMATIC:
        return m, (_ZERO,) * 3, (_ZERO,) * 9
    a = tuple(joint.axis)
    a_base = tuple(sp.expand(sum((r[3 * k + j] * a[j] for j in range(3)), _ZERO)) for k in range(3))
    vertical = _is_zero(a_base[0]) and _is_zero(a_base[1])
    spin = sp.expand(sum((a[r_] * i_o[3 * r_ + c] * a[c] for r_ in range(3) for c in range(3)), _ZERO))
    i_out = tuple(sp.expand(spin * a[r_] * a[c]) for r_ in range(3) for c in range(3))
    return _ZERO, ((_ZERO,) * 3 if vertical else h), i_out
