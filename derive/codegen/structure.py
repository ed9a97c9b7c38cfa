"""Rewrite chain quantities through absolute link angles before CSE.

For a planar serial arm the absolute angles are theta = S q (S the lower
triangular matrix of ones) and the absolute rates omega = S dq. A generalised
force (g, C dq, the momentum) is then f = S^T f_abs, i.e. the tail sum
f_k = f_abs_k + f_{k+1}, and the inertia matrix is M = S^T M_abs S. In
absolute coordinates every entry is short: f_abs_k is a sum of
coefficient * trig(theta_k - theta_j) * omega_j^2 (or cos theta_k for gravity),
M_abs_ab = K_ab cos(theta_a - theta_b). Writing the outputs as those tail sums,
with like terms collected and their parameter coefficients factored
(l1 (m2 r2 + l2 m3) instead of l1 m2 r2 + l1 l2 m3), lets the joint CSE share
the tails and the trig terms. Every step is an exact identity: f_abs = S^-T f
is inverted by the tail sum, and dq -> omega is an invertible substitution.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence

import sympy as sp

from ..simplify import planar_trigsimp, symbolic_solve
from .dag import symbols_in

FORCE = "force"  # a generalised force or momentum: transforms with S^T
INERTIA = "inertia"  # the joint-space inertia matrix: S^T M_abs S
SOLVE = "solve"  # A^-1 b with A an inertia and b a force (forward dynamics): both rewritten, then solved


def _rates(dq: Sequence[sp.Symbol]):
    """omega placeholders, dq in terms of omega, omega in terms of dq."""
    n = len(dq)
    omega = [sp.Dummy(f"omega{k + 1}", real=True) for k in range(n)]
    dq_of_omega = {dq[0]: omega[0]}
    dq_of_omega.update({dq[k]: omega[k] - omega[k - 1] for k in range(1, n)})
    omega_of_dq = {omega[k]: sp.Add(*dq[: k + 1]) for k in range(n)}
    return omega, dq_of_omega, omega_of_dq


def collect_state(expr: sp.Expr, state: set) -> sp.Expr:
    """Sum over distinct state-dependent factors, each with a factored parameter coefficient."""
    groups: dict[sp.Expr, list[sp.Expr]] = defaultdict(list)
    order: list[sp.Expr] = []
    for term in sp.Add.make_args(sp.expand(expr)):
        coeff, dependent = term.as_independent(*state, as_Add=False)
        if dependent not in groups:
            order.append(dependent)
        groups[dependent].append(coeff)
    return sp.Add(*[sp.factor(sp.Add(*groups[d])) * d for d in order])


def _state_symbols(exprs, params: set) -> set:
    free = set()
    for x in exprs:
        free |= symbols_in([x])
    return free - params


def force_tail_sum(f: Sequence[sp.Expr], dq: Sequence[sp.Symbol], params: set) -> tuple[sp.Expr, ...]:
    """f_k = sum_{i >= k} f_abs_i, f_abs in absolute rates, collected."""
    n = len(f)
    omega, dq_of_omega, omega_of_dq = _rates(dq)
    state = _state_symbols(f, params) | set(omega)
    parts = []
    for k in range(n):
        f_abs = sp.expand(f[k] - (f[k + 1] if k + 1 < n else 0))
        f_abs = planar_trigsimp(f_abs.xreplace(dq_of_omega))
        parts.append(collect_state(f_abs, state))
    return tuple(sp.Add(*parts[k:]).xreplace(omega_of_dq) for k in range(n))


def inertia_tail_sum(m: Sequence[sp.Expr], n: int, params: set) -> tuple[sp.Expr, ...]:
    """M_ij = sum_{a >= i, b >= j} M_abs_ab with M_abs = S^-T M S^-1, collected (row-major)."""

    def entry(i, j):
        return m[i * n + j] if i < n and j < n else sp.Integer(0)

    state = _state_symbols(m, params)
    m_abs = {}
    for a in range(n):
        for b in range(n):
            diff = entry(a, b) - entry(a + 1, b) - entry(a, b + 1) + entry(a + 1, b + 1)
            m_abs[a, b] = collect_state(planar_trigsimp(sp.expand(diff)), state)
    return tuple(sp.Add(*[m_abs[a, b] for a in range(i, n) for b in range(j, n)]) for i in range(n) for j in range(n))


def solve_tail_sums(a: Sequence[sp.Expr], b: Sequence[sp.Expr], dq, params: set) -> tuple[sp.Expr, ...]:
    """A^-1 b over the rewritten A (inertia) and b (force): the solve's right-hand
    side gets the short C dq + g of the tail sums instead of the expanded
    Christoffel products. Exact: both rewrites are identities."""
    n = len(b)
    a_short = inertia_tail_sum(a, n, params)
    b_short = force_tail_sum(b, dq, params)
    return tuple(symbolic_solve(sp.Matrix(n, n, a_short), sp.Matrix(b_short), symmetric=True))


def restructure(
    kind: str | None, values: tuple[sp.Expr, ...], dq, params: set, system: tuple = ()
) -> tuple[sp.Expr, ...]:
    """Apply the rewrite a spec output asks for (None: unchanged)."""
    if kind is None:
        return values
    if kind == SOLVE:
        a, b = system
        return solve_tail_sums(a, b, dq, params)
    if kind == FORCE:
        return force_tail_sum(values, dq, params)
    if kind == INERTIA:
        n = int(round(len(values) ** 0.5))
        return inertia_tail_sum(values, n, params)
    raise ValueError(f"unknown structure {kind!r}")
