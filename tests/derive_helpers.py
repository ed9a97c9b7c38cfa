"""Helpers shared by the derivation tests: cached models, numeric functions of
the robot files, seeded random states and assertions that name the entry.

Derivations are cached per link count and compiled numeric functions per
(robot, expression, inputs), so a whole test session derives each arm once.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from derive import Robot, derive_model, load_robot

ROOT = Path(__file__).resolve().parents[1]
ARM3 = ROOT / "robots" / "planar3.yaml"  # the report's arm
ARM4 = ROOT / "robots" / "planar4.yaml"  # unequal links, masses and centres of mass

N_STATES = 100  # random states per numeric check


@cache
def model(n: int):
    """The symbolic model of an n-link arm (derived once per session)."""
    return derive_model(n)


@cache
def robot(path: Path):
    return load_robot(path)


def arguments(m, name: str) -> list[sp.Symbol]:
    """The flat (row-major) symbol list of one named input of model m."""
    s, k = m.state, m.gains
    table = {
        "q": s.q,
        "dq": s.dq,
        "ddq": s.ddq,
        "tau": s.tau,
        "q_d": k.q_d,
        "K_p": k.k_p,
        "K_d": k.k_d,
        "x_d": k.x_d,
        "K": k.k_t,
        "D": k.d_t,
        "D_null": k.d_null,
        "K_I": k.k_i,
        "k_s": k.k_s,
        "m_threshold": k.m_threshold,
        "eps": k.eps,
        "lam": k.lam,
        "dt": k.dt,
        "sigma": m.sigma,
        "tau_hat": m.tau_hat,
        "tau_ext": m.tau_ext,
    }
    value = table[name]
    return list(value) if isinstance(value, sp.MatrixBase) else [value]


class NumericArm:
    """Numeric functions of one robot: a model expression with the robot file's
    exact parameter values substituted, compiled to numpy over named inputs."""

    def __init__(self, source):
        """source: a robot file path or an already-built derive.Robot."""
        self.robot = source if isinstance(source, Robot) else robot(source)
        self.model = model(self.robot.dof)
        self.n = self.robot.dof
        self.values = self.model.params.values(self.robot)
        self._cache: dict = {}

    def fn(self, key: str, *inputs: str):
        """f(*arrays) evaluating model.expr[key] at the given named inputs."""
        cache_key = (key, inputs)
        if cache_key not in self._cache:
            self._cache[cache_key] = self.expr_fn(self.model.expr[key], *inputs)
        return self._cache[cache_key]

    def expr_fn(self, expr, *inputs: str):
        """Like fn, for an expression built by the test (robot symbols allowed)."""
        flat = [sym for name in inputs for sym in arguments(self.model, name)]
        raw = compile_numeric(flat, expr, self.values)
        shape = expr.shape if isinstance(expr, sp.MatrixBase) else None
        if shape is not None and shape[1] == 1:
            shape = (shape[0],)  # column vectors come back 1-D

        def evaluate(*arrays):
            if len(arrays) != len(inputs):
                raise TypeError(f"expected inputs {inputs}, got {len(arrays)} arrays")
            args = np.concatenate([np.ravel(np.asarray(a, dtype=float)) for a in arrays]) if arrays else []
            out = np.asarray(raw(*args), dtype=float)
            return out.reshape(shape) if shape is not None else float(out[0])

        return evaluate


def compile_numeric(args: list[sp.Symbol], expr, values: dict):
    """A numpy function of args evaluating expr with values substituted.

    CSE comes first: the model's expressions are DAGs whose trees are huge
    (the 4-link dynamic projector has millions of tree nodes), and lambdify,
    xreplace and atoms walk trees without memo (minutes), while
    sp.cse(order="none") is DAG-aware (tens of milliseconds). The reduced
    expressions are small, so substitution and printing are cheap.
    """
    exprs = list(expr) if isinstance(expr, sp.MatrixBase) else [sp.sympify(expr)]
    temps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_cse"), order="none")
    arg_names = [sp.Symbol(f"_a{i}") for i in range(len(args))]
    rename = {**values, **dict(zip(args, arg_names))}
    known = set(arg_names)
    printer = NumPyPrinter({"fully_qualified_modules": True, "inline": True, "allow_unknown_functions": False})
    lines = [f"def _numeric({', '.join(map(str, arg_names))}):"]
    for sym, sub in temps:
        sub = sub.xreplace(rename)
        _check_free(sub, known, args)
        lines.append(f"    {sym} = {printer.doprint(sub)}")
        known.add(sym)
    outputs = []
    for out in reduced:
        out = out.xreplace(rename)
        _check_free(out, known, args)
        outputs.append(printer.doprint(out))
    lines.append(f"    return [{', '.join(outputs)}]")
    namespace = {"numpy": np}
    exec("\n".join(lines), namespace)  # noqa: S102 (our own printed code)
    return namespace["_numeric"]


def _check_free(expr, known, args):
    free = expr.free_symbols - known
    if free:
        raise ValueError(f"inputs {[str(a) for a in args]} leave free symbols {sorted(map(str, free))}")


@cache
def arm(path: Path = ARM3) -> NumericArm:
    return NumericArm(path)


def random_states(n: int, count: int = N_STATES, seed: int = 0):
    """count seeded (q, dq) pairs: q uniform in [-pi, pi), dq in [-2, 2) rad/s."""
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, n), rng.uniform(-2.0, 2.0, n)) for _ in range(count)]


def random_spd(rng: np.random.Generator, n: int, lo: float = 0.5, hi: float = 50.0) -> np.ndarray:
    """A random symmetric positive definite matrix with eigenvalues in [lo, hi]."""
    basis, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return (basis * rng.uniform(lo, hi, n)) @ basis.T


def assert_close(what: str, got, expected, atol: float, rtol: float = 0.0, where: str = "") -> None:
    """Fail naming the worst entry of `what`, with expected, got and the difference."""
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    if got.shape != expected.shape:
        raise AssertionError(f"{what}{where}: shape {got.shape}, expected {expected.shape}")
    if not np.all(np.isfinite(got)):
        raise AssertionError(f"{what}{where}: non-finite entries {got}")
    excess = np.abs(got - expected) - (atol + rtol * np.abs(expected))
    if np.any(excess > 0):
        idx = np.unravel_index(np.argmax(excess), got.shape) if got.ndim else ()
        label = f"{what}[{', '.join(map(str, idx))}]" if idx else what
        raise AssertionError(
            f"{label}{where}: expected {expected[idx]:.15g}, got {got[idx]:.15g}, "
            f"|diff| = {abs(got[idx] - expected[idx]):.3g} > {atol + rtol * abs(expected[idx]):.3g}"
        )


def at(q, dq=None) -> str:
    """A short state label for failure messages."""
    text = f" at q = {np.array2string(np.asarray(q), precision=4)}"
    return text + (f", dq = {np.array2string(np.asarray(dq), precision=4)}" if dq is not None else "")


def trig_normal_form(expr, q) -> sp.Expr:
    """A canonical form of a rational function of sin q_i, cos q_i: zero iff expr is.

    Angle sums are expanded to sin/cos of single joint angles, which become
    polynomial variables S_i, C_i; the numerator is then reduced modulo
    S_i^2 + C_i^2 - 1. These polynomials are a Groebner basis (coprime
    leading terms S_i^2), so the remainder, of degree <= 1 in every S_i, is
    unique: this decides trigonometric identities instead of hoping that
    simplify() finds them.
    """
    s_vars = [sp.Symbol(f"S_{i}") for i in range(len(q))]
    c_vars = [sp.Symbol(f"C_{i}") for i in range(len(q))]
    e = sp.expand_trig(sp.sympify(expr))
    e = e.xreplace({f(qi): v for qi, sv, cv in zip(q, s_vars, c_vars) for f, v in ((sp.sin, sv), (sp.cos, cv))})
    leftover = [a for a in e.atoms(sp.Function) if a.free_symbols & set(q)]
    if leftover:
        raise ValueError(f"not a rational function of sin/cos of single joint angles: {leftover}")
    numerator, _ = sp.fraction(sp.together(e))
    numerator = sp.expand(numerator)
    if numerator == 0:
        return sp.Integer(0)
    circle = [sv**2 + cv**2 - 1 for sv, cv in zip(s_vars, c_vars)]
    _, remainder = sp.reduced(numerator, circle, *s_vars, *c_vars, order="lex")
    return sp.expand(remainder)


def assert_trig_identity(what: str, lhs, rhs, q) -> None:
    """lhs == rhs as functions of q (entrywise for matrices), decided exactly."""
    lhs, rhs = sp.sympify(lhs), sp.sympify(rhs)
    if isinstance(lhs, sp.MatrixBase) != isinstance(rhs, sp.MatrixBase) or (
        isinstance(lhs, sp.MatrixBase) and lhs.shape != rhs.shape
    ):
        raise AssertionError(f"{what}: shapes differ")
    pairs = zip(lhs, rhs) if isinstance(lhs, sp.MatrixBase) else [(lhs, rhs)]
    for idx, (a, b) in enumerate(pairs):
        rest = trig_normal_form(a - b, q)
        if rest != 0:
            label = f"{what}[{idx // lhs.cols}, {idx % lhs.cols}]" if isinstance(lhs, sp.MatrixBase) else what
            raise AssertionError(f"{label}: lhs - rhs reduces to {rest}, not 0")


def simulate_observer(
    a: NumericArm, dt: float, duration: float, tau_ext, k_i: float = 10.0, report_coriolis: bool = False
):
    """Run the discrete momentum observer along a simulated motion of arm a.

    Plant: rigid-body forward dynamics (RK4, step dt, torque held over the step)
    under a joint PD + g law from q0 = [90, -45, 35] deg to q_d = [-30, 60, -40] deg,
    plus the constant external torque tau_ext. The observer is called after each
    plant step with the new measurement and the torque applied over that step.
    report_coriolis=True integrates the report's C q' instead of C^T q' (erratum 3).
    Returns (times, tau_hat history, max |q'| reached).
    """
    m, n = a.model, a.n
    fd = a.fn("forward_dynamics", "q", "dq", "tau")
    law = a.fn("joint_pd", "q", "dq", "q_d", "K_p", "K_d")
    sigma0 = a.fn("observer_init_sigma", "q", "dq")
    if report_coriolis:
        sigma_next = m.sigma + m.gains.dt * m["observer_integrand_report"]
        tau_hat_next = m.gains.k_i * (m["momentum"] - sigma_next)
        step_sigma = a.expr_fn(sigma_next, "q", "dq", "tau", "dt", "sigma", "tau_hat")
        step_tau_hat = a.expr_fn(tau_hat_next, "q", "dq", "tau", "K_I", "dt", "sigma", "tau_hat")
    else:
        step_sigma = a.fn("observer_step_sigma", "q", "dq", "tau", "dt", "sigma", "tau_hat")
        step_tau_hat = a.fn("observer_step_tau_hat", "q", "dq", "tau", "K_I", "dt", "sigma", "tau_hat")
    tau_ext = np.asarray(tau_ext, dtype=float)
    q, dq = np.deg2rad([90.0, -45.0, 35.0]), np.zeros(n)
    q_d, k_p, k_d = np.deg2rad([-30.0, 60.0, -40.0]), 30 * np.eye(n), 8 * np.eye(n)
    gain = k_i * np.eye(n)
    sigma, tau_hat = sigma0(q, dq), np.zeros(n)

    def rhs(state, tau):
        return np.concatenate([state[n:], fd(state[:n], state[n:], tau + tau_ext)])

    steps = int(round(duration / dt))
    history, fastest = np.zeros((steps, n)), 0.0
    for k in range(steps):
        tau = law(q, dq, q_d, k_p, k_d)
        s = np.concatenate([q, dq])
        k1 = rhs(s, tau)
        k2 = rhs(s + dt / 2 * k1, tau)
        k3 = rhs(s + dt / 2 * k2, tau)
        k4 = rhs(s + dt * k3, tau)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q, dq = s[:n], s[n:]
        sigma, tau_hat = step_sigma(q, dq, tau, dt, sigma, tau_hat), step_tau_hat(q, dq, tau, gain, dt, sigma, tau_hat)
        history[k] = tau_hat
        fastest = max(fastest, float(np.max(np.abs(dq))))
    return dt * np.arange(1, steps + 1), history, fastest


def settle_impedance(
    a: NumericArm, q0, x_d, k: float = 40.0, d: float = 15.0, gravity_compensation: bool = True, duration: float = 60.0
):
    """Rest state of the translational impedance law (Task 8 gains by default).

    Plant: rigid-body forward dynamics plus the robot file's joint viscous
    friction; law J^T (-K (x - x_d) - D x') (+ g). Integrated with scipy's
    adaptive RK45 (rtol 1e-9) from rest at q0 for `duration` seconds.
    Returns (q at the end, |q'| at the end).
    """
    from scipy.integrate import solve_ivp

    n = a.n
    fd, jac, fk = a.fn("forward_dynamics", "q", "dq", "tau"), a.fn("jacobian_translational", "q"), a.fn("fk", "q")
    grav = a.fn("gravity_torque", "q")
    friction = np.array([float(link.damping) for link in a.robot.links])
    x_d = np.asarray(x_d, dtype=float)

    def rhs(_, s):
        q, dq = s[:n], s[n:]
        jt = jac(q)
        tau = jt.T @ (-k * (fk(q)[:2] - x_d) - d * (jt @ dq))
        if gravity_compensation:
            tau = tau + grav(q)
        return np.concatenate([dq, fd(q, dq, tau - friction * dq)])

    sol = solve_ivp(
        rhs, (0.0, duration), np.concatenate([np.asarray(q0, dtype=float), np.zeros(n)]), rtol=1e-9, atol=1e-9
    )
    if not sol.success:
        raise RuntimeError(f"integration failed: {sol.message}")
    return sol.y[:n, -1], float(np.linalg.norm(sol.y[n:, -1]))


# ---------------------------------------------------------------- Task 8 as printed in the report

TASK8_Q0_DEG = [-90.0, -45.0, 0.0]
PRINTED_J_REACHABLE = [[-0.5000, -0.4455, -0.1125], [-0.0000, 0.3289, 0.3138], [1.0, 1.0, 1.0]]  # x_d = [0, 0.5]
PRINTED_J_UNREACHABLE = [[0.4828, 0.1494, -0.0863], [-0.5577, -0.5577, -0.3220], [1.0, 1.0, 1.0]]  # x_d = [0, 1.5]
PRINTED_DET_REACHABLE = -0.1103
PRINTED_DET_UNREACHABLE = -0.0153  # erratum 2: the printed matrix has det -0.0786


def joint_angles_from_pose_jacobian(j, lengths):
    """q of a planar serial arm from its 3 x n pose Jacobian.

    Column i is [-(y - y_i), x - x_i, 1] with (x_i, y_i) joint i, so column i
    minus column i+1 (the last column alone) is l_i [-sin theta_i, cos theta_i].
    Returns q and the norms |(sin, cos)| (1 when the lengths fit the matrix).
    """
    j = np.asarray(j, dtype=float)
    links = np.column_stack([j[:2, :-1] - j[:2, 1:], j[:2, -1]]) / np.asarray(lengths)
    theta = np.arctan2(-links[0], links[1])
    return np.concatenate([[theta[0]], np.diff(theta)]), np.hypot(links[0], links[1])
