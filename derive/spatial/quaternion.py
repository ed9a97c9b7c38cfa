"""The tool orientation as a unit quaternion, from its rotation matrix (Shepperd's method).

The quaternion is (w, x, y, z), Hamilton convention, R = R(q) with q = (cos θ/2, sin θ/2 u) for the
rotation (θ, u); of the pair ±q it is the one with w ≥ 0 (at w = 0, a half turn, either sign of the
axis). The branch is chosen as in Shepperd's method (w when trace > 0, else the largest diagonal entry),
so the component it starts from has 4c² ≥ 1 and nothing is divided by a small number. Every branch is
computed (straight-line code), so each square root's argument is clamped to ≥ 1: that changes nothing in
the chosen branch and keeps the others finite (no NaN, no division by zero, no numpy warning).
"""

from __future__ import annotations

import sympy as sp

from .program import Program

HALF, QUARTER = sp.Rational(1, 2), sp.Rational(1, 4)


def _at_least_one(value) -> sp.Expr:
    return sp.Piecewise((value, value > 1), (1, True))


def _sign_of(value) -> sp.Expr:
    """+1 or -1, the sign of value (+1 at 0)."""
    return sp.Piecewise((-1, value < 0), (1, True))


def rotation_to_quaternion(pr: Program, r) -> list[sp.Expr]:
    """(w, x, y, z) of rotation matrix r (entries names of pr), w ≥ 0."""
    trace = pr.name(r[0, 0] + r[1, 1] + r[2, 2])
    wx, wy, wz = pr.name(r[2, 1] - r[1, 2]), pr.name(r[0, 2] - r[2, 0]), pr.name(r[1, 0] - r[0, 1])
    xy, xz, yz = pr.name(r[0, 1] + r[1, 0]), pr.name(r[0, 2] + r[2, 0]), pr.name(r[1, 2] + r[2, 1])

    # w branch (trace > 0: 4w^2 = 1 + trace > 1)
    w = pr.name(HALF * sp.sqrt(_at_least_one(pr.name(1 + trace))))
    inv = pr.name(QUARTER / w)
    by_w = (w, pr.name(wx * inv), pr.name(wy * inv), pr.name(wz * inv))

    def diagonal(i: int, skew, pair_a, pair_b) -> tuple:
        """The branch of the largest diagonal entry i: component i from it, w made >= 0 by its sign."""
        j, k = (i + 1) % 3, (i + 2) % 3
        big = pr.name(HALF * sp.sqrt(_at_least_one(pr.name(1 + r[i, i] - r[j, j] - r[k, k]))) * _sign_of(skew))
        inv_big = pr.name(QUARTER / big)
        out = [pr.name(skew * inv_big), None, None, None]
        out[1 + i] = big
        out[1 + j], out[1 + k] = pr.name(pair_a * inv_big), pr.name(pair_b * inv_big)
        return tuple(out)

    by_x = diagonal(0, wx, xy, xz)
    by_y = diagonal(1, wy, yz, xy)
    by_z = diagonal(2, wz, xz, yz)
    r00, r11, r22 = r[0, 0], r[1, 1], r[2, 2]
    return [
        pr.name(
            sp.Piecewise(
                (by_w[c], trace > 0),
                (sp.Piecewise((by_x[c], r00 >= r22), (by_z[c], True)), r00 >= r11),
                (sp.Piecewise((by_y[c], r11 >= r22), (by_z[c], True)), True),
            )
        )
        for c in range(4)
    ]
