"""A physically consistent full parameter vector theta with K theta = theta_b, and its robot file.

The fitted base parameters theta_b fix K theta only: theta = theta_0 + N z with
N a basis of K's null space (scipy.linalg.null_space of the manifest's exact K,
in floats) and theta_0 the point of that affine set nearest the prior (the
input robot file's theta, Coulomb and offset 0). Among those, the one closest
to the prior in the relative norm sum ((theta_k - prior_k) / s_k)^2
(s_k = |prior_k|, or the typical size of its kind where the prior is 0) that
satisfies, per link i and joint i,

    m_i >= MIN_VALUE                      a positive mass
    0 <= mx_i <= m_i l_i                  the centre of mass on the link, 0 <= r_i <= l_i
    zz_i m_i - mx_i^2 >= MIN_VALUE m_i    a positive inertia about the com, I_i = zz_i - mx_i^2 / m_i > 0
    fv_i >= 0, fc_i >= 0                  friction that dissipates

is found by scipy.optimize.minimize(method="SLSQP") over z; the equality is
exact by construction. A parameter fully fixed by theta_b (every friction
term) that breaks its bound, or an optimum that still breaks one, is refused in
one line naming the bound: no physically consistent robot has these base
parameters (then the log does not excite the arm enough, or the model lacks
something the plant has).

The robot file written from it has the input file's name (or another),
lengths and gravity copied exactly, mass m_i, com mx_i / m_i, inertia
zz_i - mx_i^2 / m_i and damping fv_i; fc and fo have no robot-file field and
are reported in fit.json. Before it is written, its own theta (from the
numbers as written) is checked: K theta_written = theta_b within
BASE_TOLERANCE relative, else the tool fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy import linalg, optimize

from derive.regressor import parameter_vector

from .fit import FitError, Identification

MIN_VALUE = 2e-9  # kg and kg m^2: above the robot file's smallest non-zero magnitude, 1e-9 (docs/input_rules.md)
ZERO_BELOW = 1e-9  # a com or damping below this is written as 0 (the robot file allows 0 or >= 1e-9)
BASE_TOLERANCE = 1e-9  # |K theta_written - theta_b| <= 1e-9 max(|theta_b|, scale of its kind)


def prior_theta(robot) -> np.ndarray:
    """theta of a robot file in floats (derive.regressor.parameter_vector: m, m r, I + m r^2 per link, then
    fv = damping, fc = fo = 0)."""
    return np.array([float(x) for x in parameter_vector(robot)])


def kind_scales(robot) -> np.ndarray:
    """Typical size of each entry of theta: mean mass, mean m l, mean m l^2, then 1 for the friction terms."""
    m = np.array([float(link.mass) for link in robot.links])
    lengths = np.array([float(link.length) for link in robot.links])
    mean = [m.mean(), (m * lengths).mean(), (m * lengths**2).mean()]
    n = robot.dof
    return np.array(mean * n + [1.0, 1.0, 1.0] * n)


@dataclass(frozen=True)
class Physical:
    theta: np.ndarray  # the consistent full theta (as written to the robot file, Coulomb and offset as fitted)
    links: list[dict]  # per link: length (Fraction), mass, com, inertia, damping (floats as written)
    coulomb: np.ndarray
    offset: np.ndarray
    base_mismatch: float  # max |K theta - theta_b| / max(|theta_b|, scale)
    distance: float  # the relative distance to the prior that was minimised


def constraint_values(theta: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """The inequalities g(theta) >= 0 (each divided by a scale) and what each says."""
    n = lengths.size
    rb = theta[: 3 * n].reshape(n, 3)
    fr = theta[3 * n :].reshape(n, 3)
    m, mx, zz = rb[:, 0], rb[:, 1], rb[:, 2]
    g, what = [], []
    for i in range(n):
        j = i + 1
        g += [m[i] - MIN_VALUE, mx[i], m[i] * lengths[i] - mx[i], zz[i] * m[i] - mx[i] ** 2 - MIN_VALUE * m[i]]
        what += [
            f"m{j} > 0 (mass of link {j})",
            f"mx{j} >= 0 (com of link {j} not behind joint {j})",
            f"mx{j} <= m{j} l{j} (com of link {j} not beyond its end)",
            f"zz{j} - mx{j}^2/m{j} > 0 (inertia of link {j} about its com)",
        ]
    for i in range(n):
        g += [fr[i, 0], fr[i, 1]]
        what += [f"fv{i + 1} >= 0 (viscous friction)", f"fc{i + 1} >= 0 (Coulomb friction)"]
    return np.array(g), what


def consistent_theta(info: Identification, theta_b: np.ndarray, robot, where: str = "<fit>") -> np.ndarray:
    """The consistent theta closest to the robot file's (see the module doc); FitError naming a broken bound."""
    K = info.K
    n = robot.dof
    lengths = np.array([float(link.length) for link in robot.links])
    prior = prior_theta(robot)
    scale = np.where(prior != 0, np.abs(prior), kind_scales(robot))
    W = 1.0 / scale
    theta0 = prior + np.linalg.lstsq(K, theta_b - K @ prior, rcond=None)[0]
    N = linalg.null_space(K)
    fixed = np.linalg.norm(N, axis=1) < 1e-12 if N.size else np.ones(K.shape[1], bool)
    g_scale = np.concatenate(
        [
            np.array([scale[3 * i], scale[3 * i + 1], scale[3 * i + 1], scale[3 * i] * scale[3 * i + 2]])
            for i in range(n)
        ]
        + [np.ones(2 * n)]
    )

    def report(theta, why):
        g, what = constraint_values(theta, lengths)
        bad = [(g[k] / g_scale[k], what[k]) for k in range(g.size) if g[k] < -1e-9 * g_scale[k]]
        bad.sort()
        shown = "; ".join(f"{w} fails by {-v:.3g} of its scale" for v, w in bad[:3])
        raise FitError(
            where,
            "physical",
            f"no physically consistent robot has these base parameters ({why}): {shown}; the log may not excite "
            "the arm enough, or the plant has what the model lacks",
        )

    # Bounds on parameters theta_b fixes alone (the friction terms): nothing to choose.
    for i in range(n):
        for idx in (3 * n + 3 * i, 3 * n + 3 * i + 1):  # fv_i, fc_i
            if fixed[idx] and theta0[idx] < 0:
                report(theta0, f"{info.names[idx]} is fixed by the fit at {theta0[idx]:.6g}")
    if N.size == 0:
        theta = theta0
    else:

        def theta_of(z):
            return theta0 + N @ z

        def objective(z):
            d = W * (theta_of(z) - prior)
            return float(d @ d)

        def gradient(z):
            return 2 * N.T @ (W * W * (theta_of(z) - prior))

        z0 = np.linalg.lstsq(W[:, None] * N, -W * (theta0 - prior), rcond=None)[0]
        cons = {"type": "ineq", "fun": lambda z: constraint_values(theta_of(z), lengths)[0] / g_scale}
        if (cons["fun"](z0) >= 0).all():
            z = z0
        else:
            res = optimize.minimize(
                objective,
                z0,
                jac=gradient,
                constraints=[cons],
                method="SLSQP",
                options={"ftol": 1e-15, "maxiter": 1000},
            )
            z = res.x
        theta = theta_of(z)
    g, _ = constraint_values(theta, lengths)
    if (g < -1e-9 * g_scale).any():
        report(theta, "the constrained least squares ended outside the bounds")
    return theta


def decimal_text(x: Fraction) -> str:
    """An exact value as a decimal when it has one (981/100 -> 9.81), else as a ratio "1/3"."""
    d = x.denominator
    twos = fives = 0
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d != 1:
        return f'"{x.numerator}/{x.denominator}"'
    digits = max(twos, fives)
    text = f"{x.numerator * 10**digits // x.denominator}"
    if digits == 0:
        return text
    sign = "-" if text.startswith("-") else ""
    body = text.lstrip("-").rjust(digits + 1, "0")
    return f"{sign}{body[:-digits]}.{body[-digits:]}".rstrip("0").rstrip(".") or "0"


def _number(x: float) -> float:
    return float(repr(float(x)))


def robot_links(theta: np.ndarray, robot) -> list[dict]:
    """Robot-file values from theta: mass, com = mx/m within [0, l], inertia = zz - mx^2/m, damping = fv."""
    n = robot.dof
    links = []
    for i, link in enumerate(robot.links):
        m, mx, zz = theta[3 * i : 3 * i + 3]
        length = Fraction(str(link.length))
        com = min(max(mx / m, 0.0), float(length))
        com = 0.0 if com < ZERO_BELOW else com
        inertia = max(zz - m * com * com, 0.0)
        fv = theta[3 * n + 3 * i]
        damping = 0.0 if fv < ZERO_BELOW else fv
        links.append(
            {
                "length": length,
                "mass": _number(m),
                "com": _number(com),
                "inertia": _number(inertia),
                "damping": _number(damping),
            }
        )
    return links


def theta_of_links(links: list[dict], coulomb, offset) -> np.ndarray:
    rigid, friction = [], []
    for k, link in enumerate(links):
        m, r, inertia = link["mass"], link["com"], link["inertia"]
        rigid += [m, m * r, inertia + m * r * r]
        friction += [link["damping"], float(coulomb[k]), float(offset[k])]
    return np.array(rigid + friction)


def physical(info: Identification, theta_b: np.ndarray, robot, where: str = "<fit>") -> Physical:
    n = robot.dof
    theta = consistent_theta(info, theta_b, robot, where)
    links = robot_links(theta, robot)
    coulomb = theta[3 * n + 1 :: 3].copy()
    offset = theta[3 * n + 2 :: 3].copy()
    written = theta_of_links(links, coulomb, offset)
    kb = info.K @ written
    base_scale = np.abs(info.K) @ np.abs(kind_scales(robot))
    mismatch = float(np.max(np.abs(kb - theta_b) / np.maximum(np.abs(theta_b), base_scale)))
    if not mismatch <= BASE_TOLERANCE:
        k = int(np.argmax(np.abs(kb - theta_b) / np.maximum(np.abs(theta_b), base_scale)))
        raise FitError(
            where,
            "physical",
            f"the consistent robot's base parameter {info.base_names[k]} is {kb[k]:.10g}, the fit's {theta_b[k]:.10g} "
            f"(relative {mismatch:.2g} > {BASE_TOLERANCE:g}): the bounds cannot hold with K theta = theta_b",
        )
    prior = prior_theta(robot)
    scale = np.where(prior != 0, np.abs(prior), kind_scales(robot))
    return Physical(
        theta=written,
        links=links,
        coulomb=coulomb,
        offset=offset,
        base_mismatch=mismatch,
        distance=float(np.linalg.norm((written - prior) / scale)),
    )


def robot_yaml(robot, links: list[dict], name: str, note: list[str]) -> str:
    """A robot file (robots/*.yaml schema) with the robot's lengths and gravity, exact, and the given links."""
    lines = [f"# {line}" for line in note]
    lines += [f"name: {name}", f"gravity: {decimal_text(Fraction(str(robot.gravity)))}", "links:"]
    for link in links:
        lines.append(
            f"  - {{length: {decimal_text(link['length'])}, mass: {link['mass']!r}, com: {link['com']!r}, "
            f"inertia: {link['inertia']!r}, damping: {link['damping']!r}}}"
        )
    return "\n".join(lines) + "\n"
