"""Excitation trajectories for identification: a finite Fourier series per joint (Swevers et al. 1997).

Joint i follows, with w_f the base frequency (rad/s) and period T = 2 pi / w_f,

    q_i(t)   = q0_i + sum_{k=1..H} ( a_ik / (k w_f) sin(k w_f t) - b_ik / (k w_f) cos(k w_f t) )
    dq_i(t)  =        sum_{k=1..H} ( a_ik cos(k w_f t) + b_ik sin(k w_f t) )
    ddq_i(t) =        sum_{k=1..H} k w_f ( -a_ik sin(k w_f t) + b_ik cos(k w_f t) )

(dq and ddq are the exact derivatives of q; a_ik, b_ik in rad/s; q0 is the mean of q over a period).
The coefficients are chosen to minimise the condition number of the stacked base regressor
Y_b(q(t_j), dq(t_j), ddq(t_j)) (the generated ``base_torque_regressor``, friction columns included)
over one period sampled at ``samples`` points t_j = j T / samples, subject to, on that grid,

    |q_i - q0_i| <= angle_i,   |dq_i| <= speed_i,   |tau_i| <= torque_i,

tau the nominal model's joint torque along the trajectory, M(q) ddq + c(q, dq) + g(q) + fv dq (the robot
file's damping as fv; the generated ``mass_coriolis_gravity``, batched). The robot file holds no limits;
the defaults (:func:`default_limits`) are angle pi/2 rad about q0, speed 2 rad/s and torque 1.5 times
the largest static gravity torque |g_i(0)| of the arm stretched horizontally (q = 0), per joint; q0
defaults to the arm hanging, [-pi/2, 0, ..., 0].

Optimisation (deterministic for a seed): a seeded global step draws ``starts`` random coefficient
sets (standard normal, harmonic k scaled by 1/k), scales each to the largest amplitude inside the
limits and keeps the best; SLSQP (scipy.optimize.minimize) then minimises log(cond) from it, with the
angle and speed limits as linear inequality constraints (exact Jacobians) and the torque limits as
nonlinear ones. Between the optimiser's samples the limits are then checked on a grid ``CHECK_REFINE``
times finer: SLSQP's end point and its start are each scaled about q0 (bisection) until the limits
hold there with a relative margin ``MARGIN`` (which covers the overshoot between the check grid's
points: tests/test_ident_excitation.py checks a grid 50 times finer), and the better one is kept.
Design time for planar3 with the defaults: 1.1 - 1.4 s (5.5 s on a loaded machine).

The criterion: ``criterion="scaled"`` (the default) minimises the condition number of the stacked base
regressor with its columns normalised to unit length: independent of the units the base parameters are
counted in, and its optimum uses most of the range. ``criterion="cond"`` minimises the condition number
of the regressor as it is, its columns in the base parameters' SI units; that number changes with the
units and with the amplitude (the gravity, Coulomb and offset columns do not grow with it), and for
planar3 its optimum lies inside the limits (about half the speed limit, a fifth of the torque limit):
under Task 11's measurement noise its logs identify joint 1's friction 2-5x less accurately
(tests/test_ident_loop.py's module doc). Both numbers are kept (``condition_number``,
``scaled_condition_number``).

An :class:`Excitation` saves to YAML (the coefficients as repr floats, so a loaded file reproduces the
trajectory bit for bit) through an atomic write; :meth:`Excitation.load` validates a file and
reports a bad one in one line ``FILE: FIELD: PROBLEM``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.optimize

from armgen.yaml_input import FieldReader, InputFileError, field_name, kind, load_yaml, short_repr
from sim.files import atomic_path

FORMAT = 1
DEFAULT_HARMONICS = 5
DEFAULT_PERIOD = 10.0  # s: w_f = 2 pi / 10 rad/s
DEFAULT_ANGLE = math.pi / 2  # rad about q0
DEFAULT_SPEED = 2.0  # rad/s
DEFAULT_TORQUE_FACTOR = 1.5  # x the largest static gravity torque |g_i(0)|
DEFAULT_STARTS = 16
CHECK_REFINE = 16  # the limits' check grid is this many times finer than the optimiser's
MARGIN = 1e-3  # relative margin the limits hold with on the check grid
LOG_COND_CAP = 35.0  # log(cond) reported for a numerically rank-deficient regressor (about log 1e15)
CRITERIA = ("cond", "scaled")
DEFAULT_CRITERION = "scaled"
KEYS = (
    "format",
    "robot",
    "joints",
    "harmonics",
    "base_frequency",
    "q0",
    "a",
    "b",
    "limits",
    "samples",
    "seed",
    "criterion",
    "condition_number",
    "scaled_condition_number",
    "start_condition_number",
)
LIMIT_KEYS = ("angle", "speed", "torque")


class ExcitationError(InputFileError):
    """A malformed excitation file: one line naming file and field."""


class DesignError(ValueError):
    """The design cannot be done as asked (bad argument, or no generated base regressor)."""


@dataclass(frozen=True)
class Limits:
    """Per-joint bounds: |q - q0| <= angle (rad), |dq| <= speed (rad/s), |tau| <= torque (N m)."""

    angle: np.ndarray
    speed: np.ndarray
    torque: np.ndarray


@dataclass(frozen=True)
class Excitation:
    robot: str  # the name of the robot it was designed for
    base_frequency: float  # w_f, rad/s
    q0: np.ndarray  # (n,) rad
    a: np.ndarray  # (n, H) rad/s
    b: np.ndarray  # (n, H) rad/s
    limits: Limits
    samples: int  # grid points per period of the condition number
    seed: int
    criterion: str  # what was minimised: "cond" (condition_number) or "scaled" (scaled_condition_number)
    condition_number: float  # of the stacked base regressor on the `samples` grid
    scaled_condition_number: float  # the same with its columns normalised to unit length
    start_condition_number: float  # the criterion's at the best seeded random start (before SLSQP)
    timings: dict = field(default_factory=dict, compare=False)  # seconds: "global", "local", "total"

    @property
    def joints(self) -> int:
        return self.a.shape[0]

    @property
    def harmonics(self) -> int:
        return self.a.shape[1]

    @property
    def period(self) -> float:
        return 2 * math.pi / self.base_frequency

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, dq, ddq), each (len(t), n), at the times t (s)."""
        return _series(self.q0, self.a, self.b, self.base_frequency, np.atleast_1d(np.asarray(t, dtype=np.float64)))

    def grid(self, samples: int | None = None) -> np.ndarray:
        """One period's sample times j T / samples, j = 0 .. samples - 1."""
        return np.arange(samples or self.samples) * (self.period / (samples or self.samples))

    def save(self, path) -> None:
        """YAML, every float as its repr (exact round trip), written atomically."""
        path = Path(path)

        def vec(v) -> str:
            return "[" + ", ".join(repr(float(x)) for x in v) + "]"

        lines = [
            "# Excitation trajectory (ident/excitation.py): finite Fourier series per joint,",
            "# q_i(t) = q0_i + sum_k a_ik/(k w_f) sin(k w_f t) - b_ik/(k w_f) cos(k w_f t), w_f = base_frequency.",
            f"format: {FORMAT}",
            f"robot: {json.dumps(self.robot)}",
            f"joints: {self.joints}",
            f"harmonics: {self.harmonics}",
            f"base_frequency: {self.base_frequency!r}  # rad/s; period {self.period:.6g} s",
            f"q0: {vec(self.q0)}  # rad",
            "a:  # rad/s, one row per joint",
            *[f"  - {vec(row)}" for row in self.a],
            "b:  # rad/s, one row per joint",
            *[f"  - {vec(row)}" for row in self.b],
            "limits:",
            f"  angle: {vec(self.limits.angle)}  # rad, |q - q0|",
            f"  speed: {vec(self.limits.speed)}  # rad/s",
            f"  torque: {vec(self.limits.torque)}  # N m",
            f"samples: {self.samples}",
            f"seed: {self.seed}",
            f"criterion: {self.criterion}",
            f"condition_number: {float(self.condition_number)!r}",
            f"scaled_condition_number: {float(self.scaled_condition_number)!r}",
            f"start_condition_number: {float(self.start_condition_number)!r}",
        ]
        with atomic_path(path) as tmp:
            tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")

    @classmethod
    def load(cls, path) -> Excitation:
        """Read and validate a saved excitation; raises ExcitationError with one line."""
        return parse(load_yaml(path, ExcitationError), path)


def _series(q0, a, b, w, t):
    k = np.arange(1, a.shape[1] + 1) * w  # k w_f
    phase = np.outer(t, k)
    s, c = np.sin(phase), np.cos(phase)
    q = q0 + (s / k) @ a.T - (c / k) @ b.T
    dq = c @ a.T + s @ b.T
    ddq = (-s * k) @ a.T + (c * k) @ b.T
    return q, dq, ddq


def _linear_maps(n: int, harmonics: int, w: float, t: np.ndarray):
    """Matrices Lq, Ld, Ldd ((len(t) n) x (2 n H)) with q - q0, dq, ddq (rows t, joints) = L x,
    x = [a.ravel(), b.ravel()]."""
    k = np.arange(1, harmonics + 1) * w
    phase = np.outer(t, k)
    s, c = np.sin(phase), np.cos(phase)
    eye = np.eye(n)

    def block(fa, fb):  # L[t n + i, i H + k] = f[t, k]: (N, H) factors of a and b -> (N n, 2 n H)
        rows = len(t) * n
        return np.hstack(
            [
                np.einsum("tk,ij->tijk", fa, eye).reshape(rows, n * harmonics),
                np.einsum("tk,ij->tijk", fb, eye).reshape(rows, n * harmonics),
            ]
        )

    return block(s / k, -c / k), block(c, s), block(-s * k, c * k)


def default_q0(n: int) -> np.ndarray:
    """The arm hanging straight down: [-pi/2, 0, ..., 0]."""
    q0 = np.zeros(n)
    q0[0] = -math.pi / 2
    return q0


def default_limits(model, robot, overrides=None) -> Limits:
    """The module's default limits for the robot, with any of angle / speed / torque (a number for
    every joint, or one per joint) taken from `overrides` (a Limits or a mapping)."""
    n = robot.dof
    g0 = np.abs(np.asarray(model.gravity_torque(np.zeros(n)), dtype=np.float64))
    values = {
        "angle": np.full(n, DEFAULT_ANGLE),
        "speed": np.full(n, DEFAULT_SPEED),
        "torque": DEFAULT_TORQUE_FACTOR * g0,
    }
    if isinstance(overrides, Limits):
        overrides = {key: getattr(overrides, key) for key in LIMIT_KEYS}
    for key, value in (overrides or {}).items():
        if key not in LIMIT_KEYS:
            raise DesignError(f"limits: unknown key {key!r} (expected {', '.join(LIMIT_KEYS)})")
        arr = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
            raise DesignError(f"limits.{key}: expected positive finite numbers, got {arr.tolist()}")
        values[key] = arr
    if np.any(values["torque"] <= 0):
        raise DesignError("limits.torque: the default (a multiple of |g(0)|) is 0 for some joint; give torque limits")
    return Limits(**values)


class _Problem:
    """The optimisation: coefficients x = [a.ravel(), b.ravel()] on a grid of one period."""

    def __init__(self, robot, model, q0, harmonics, w, limits: Limits, samples: int):
        self.n, self.h, self.w, self.q0, self.limits = robot.dof, harmonics, w, q0, limits
        self.model = model
        if "base_torque_regressor" not in model.functions:
            raise DesignError(
                f"the generated code of robot {robot.name!r} has no base_torque_regressor "
                "(generated before the identification functions existed: regenerate it)"
            )
        self.fv = np.array([float(link.damping) for link in robot.links])
        period = 2 * math.pi / w
        self.t = np.arange(samples) * (period / samples)
        self.t_check = np.arange(samples * CHECK_REFINE) * (period / (samples * CHECK_REFINE))
        self.lq, self.ld, self.ldd = _linear_maps(self.n, harmonics, w, self.t)
        self.size = 2 * self.n * harmonics

    def split(self, x):
        return x[: self.n * self.h].reshape(self.n, self.h), x[self.n * self.h :].reshape(self.n, self.h)

    def states(self, x, t=None):
        a, b = self.split(x)
        return _series(self.q0, a, b, self.w, self.t if t is None else t)

    def torque(self, q, dq, ddq):
        mass, c, g = self.model.mass_coriolis_gravity(q, dq)
        return np.einsum("kij,kj->ki", mass, ddq) + c + g + self.fv * dq

    def stacked(self, x) -> np.ndarray:
        yb = np.asarray(self.model.base_torque_regressor(*self.states(x)))
        return yb.reshape(-1, yb.shape[-1])

    def log_cond(self, x, scaled: bool = False) -> float:
        """log of the condition number of the stacked base regressor (scaled: of its columns
        normalised to unit length, i.e. independent of the base parameters' units)."""
        y = self.stacked(x)
        if scaled:
            norms = np.linalg.norm(y, axis=0)
            if np.any(norms == 0):
                return LOG_COND_CAP
            y = y / norms
        s = np.linalg.svd(y, compute_uv=False)
        if s[-1] <= s[0] * math.exp(-LOG_COND_CAP):
            return LOG_COND_CAP
        return float(np.log(s[0] / s[-1]))

    def cond(self, x, scaled: bool = False) -> float:
        return float(np.exp(self.log_cond(x, scaled)))

    def violation(self, x, t) -> float:
        """max over t and joints of |value| / limit - 1 over the three limits (<= 0: inside)."""
        q, dq, ddq = self.states(x, t)
        tau = self.torque(q, dq, ddq)
        lim = self.limits
        return float(
            max(
                np.max(np.abs(q - self.q0) / lim.angle),
                np.max(np.abs(dq) / lim.speed),
                np.max(np.abs(tau) / lim.torque),
            )
            - 1.0
        )

    def scale_inside(self, x, t, margin: float, upper: float) -> float:
        """The largest s <= upper (to about 1e-9 relative) with s x inside (1 - margin) x limits on t.
        q - q0 and dq scale with s; the torque does not, so s is bisected."""

        def inside(s):
            return self.violation(s * x, t) <= -margin

        if inside(upper):
            return upper
        lo, hi = 0.0, upper
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if inside(mid) else (lo, mid)
            if hi - lo <= 1e-9 * hi:
                break
        return lo

    def constraints(self):
        lim = self.limits
        qa = np.tile(lim.angle, len(self.t))
        sp = np.tile(lim.speed, len(self.t))
        lq, ld = self.lq, self.ld
        return [
            {"type": "ineq", "fun": lambda x: qa - lq @ x, "jac": lambda x: -lq},
            {"type": "ineq", "fun": lambda x: qa + lq @ x, "jac": lambda x: lq},
            {"type": "ineq", "fun": lambda x: sp - ld @ x, "jac": lambda x: -ld},
            {"type": "ineq", "fun": lambda x: sp + ld @ x, "jac": lambda x: ld},
            {"type": "ineq", "fun": lambda x: (1.0 - np.abs(self.torque(*self.states(x))) / lim.torque).ravel()},
        ]


def _random_direction(rng: np.random.Generator, n: int, harmonics: int) -> np.ndarray:
    """Standard normal coefficients, harmonic k divided by k (a smooth random series)."""
    k = np.arange(1, harmonics + 1)
    a = rng.standard_normal((n, harmonics)) / k
    b = rng.standard_normal((n, harmonics)) / k
    return np.concatenate([a.ravel(), b.ravel()])


def _setup(robot, harmonics, base_frequency, q0, limits, samples, generated):
    from sim.model import generated_model

    n = robot.dof
    if isinstance(harmonics, bool) or not isinstance(harmonics, int) or harmonics < 1:
        raise DesignError(f"harmonics: expected a positive integer, got {short_repr(harmonics)}")
    w = float(base_frequency)
    if not math.isfinite(w) or w <= 0:
        raise DesignError(f"base_frequency: expected a positive number (rad/s), got {short_repr(base_frequency)}")
    q0 = default_q0(n) if q0 is None else np.asarray(q0, dtype=np.float64).reshape(-1)
    if q0.shape != (n,) or not np.all(np.isfinite(q0)):
        raise DesignError(f"q0: expected {n} finite angles (rad), got {short_repr(np.asarray(q0).tolist())}")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise DesignError(f"samples: expected a positive integer, got {short_repr(samples)}")
    if samples < 2 * harmonics + 1:
        raise DesignError(f"samples: {samples} points per period cannot resolve {harmonics} harmonics")
    model = generated_model(robot, generated)
    return _Problem(robot, model, q0, harmonics, w, default_limits(model, robot, limits), samples)


def _excitation(problem: _Problem, robot, x, samples, seed, criterion, start_cond, timings) -> Excitation:
    a, b = problem.split(x)
    return Excitation(
        robot=robot.name,
        base_frequency=problem.w,
        q0=problem.q0.copy(),
        a=a.copy(),
        b=b.copy(),
        limits=problem.limits,
        samples=samples,
        seed=seed,
        criterion=criterion,
        condition_number=problem.cond(x),
        scaled_condition_number=problem.cond(x, scaled=True),
        start_condition_number=start_cond,
        timings=timings,
    )


def random_start(
    robot,
    *,
    harmonics: int = DEFAULT_HARMONICS,
    base_frequency: float = 2 * math.pi / DEFAULT_PERIOD,
    q0=None,
    limits=None,
    samples: int | None = None,
    seed: int = 0,
    criterion: str = DEFAULT_CRITERION,
    generated=None,
) -> Excitation:
    """One seeded random series scaled to the largest amplitude inside the limits (no optimisation):
    what an unoptimised excitation gives."""
    samples = samples or 20 * harmonics
    problem = _setup(robot, harmonics, base_frequency, q0, limits, samples, generated)
    x = _random_direction(np.random.default_rng(seed), problem.n, harmonics)
    x = x * problem.scale_inside(x, problem.t_check, MARGIN, 1e3)
    _criterion(criterion)
    return _excitation(problem, robot, x, samples, seed, criterion, problem.cond(x, criterion == "scaled"), {})


def design(
    robot,
    *,
    harmonics: int = DEFAULT_HARMONICS,
    base_frequency: float = 2 * math.pi / DEFAULT_PERIOD,
    q0=None,
    limits=None,
    seed: int = 0,
    samples: int | None = None,
    starts: int = DEFAULT_STARTS,
    maxiter: int = 200,
    criterion: str = DEFAULT_CRITERION,
    generated=None,
) -> Excitation:
    """The optimised excitation for robot (a derive.robot.Robot); see the module doc.

    harmonics H, base_frequency w_f (rad/s), q0 (rad, default hanging), limits (a Limits or a mapping
    with any of angle / speed / torque, the rest defaulted), seed of the global step, samples per
    period of the condition number (default 20 H), starts: random draws of the global step,
    criterion: "cond" minimises the condition number of the stacked base regressor as it is (in the
    base parameters' SI units), "scaled" that of its columns normalised to unit length."""
    began = time.perf_counter()
    samples = samples or 20 * harmonics
    problem = _setup(robot, harmonics, base_frequency, q0, limits, samples, generated)
    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise DesignError(f"starts: expected a positive integer, got {short_repr(starts)}")
    scaled = _criterion(criterion) == "scaled"

    def objective(x):
        return problem.log_cond(x, scaled)

    rng = np.random.default_rng(seed)
    best, best_cond = None, math.inf
    for _ in range(starts):
        x = _random_direction(rng, problem.n, harmonics)
        x = x * problem.scale_inside(x, problem.t, 0.0, 1e3)
        cond = objective(x)
        if cond < best_cond:
            best, best_cond = x, cond
    after_global = time.perf_counter()
    result = scipy.optimize.minimize(
        objective,
        best,
        method="SLSQP",
        constraints=problem.constraints(),
        options={"maxiter": maxiter, "ftol": 1e-9},
    )
    # The limits between the optimiser's samples: each candidate (SLSQP's end point, which may lie
    # slightly outside, or is any point when it failed; and its start) is scaled about q0 until they
    # hold on the check grid, and the better one kept.
    candidates = [c * problem.scale_inside(c, problem.t_check, MARGIN, 1.0) for c in (result.x, best)]
    x = min(candidates, key=objective)
    done = time.perf_counter()
    timings = {"global": after_global - began, "local": done - after_global, "total": done - began}
    return _excitation(
        problem, robot, x, samples, seed, criterion, float(np.exp(best_cond)), timings | {"slsqp": result.message}
    )


def _criterion(criterion) -> str:
    if criterion not in CRITERIA:
        raise DesignError(f"criterion: expected one of {', '.join(CRITERIA)}, got {short_repr(criterion)}")
    return criterion


# ----------------------------------------------------------------------------- loading


class _Reader(FieldReader):
    error = ExcitationError

    def integer(self, where, value, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(where, f"expected an integer, got {kind(value)} {short_repr(value)}")
        if value < minimum:
            self.fail(where, f"must be >= {minimum}, got {short_repr(value)}")
        return value

    def vector(self, where, value, size: int, **bounds) -> np.ndarray:
        if not isinstance(value, list):
            self.fail(where, f"expected a list of {size} numbers, got {kind(value)}")
        if len(value) != size:
            self.fail(where, f"expected {size} numbers, got {len(value)}")
        return np.array([self.number(f"{where}[{i}]", v, **bounds) for i, v in enumerate(value)], dtype=np.float64)

    def matrix(self, where, value, rows: int, cols: int) -> np.ndarray:
        if not isinstance(value, list):
            self.fail(where, f"expected {rows} rows (one per joint), got {kind(value)}")
        if len(value) != rows:
            self.fail(where, f"expected {rows} rows (one per joint), got {len(value)}")
        return np.array([self.vector(f"{where}[{i}]", row, cols) for i, row in enumerate(value)]).reshape(rows, cols)

    def mapping(self, where, value, keys) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected a mapping, got {kind(value)}")
        prefix = "" if where == "<file>" else f"{where}."
        for key in value:
            if key not in keys:
                self.fail(f"{prefix}{field_name(key)}", f"unknown key (expected one of {', '.join(keys)})")
        for key in keys:
            if key not in value:
                self.fail(f"{prefix}{key}", "missing")
        return value


def parse(data, path="<memory>") -> Excitation:
    """Validate an already-parsed excitation document."""
    r = _Reader(path)
    if data is None:
        r.fail("<file>", "empty file")
    d = r.mapping("<file>", data, KEYS)
    if isinstance(d["format"], bool) or d["format"] != FORMAT:
        r.fail("format", f"expected {FORMAT}, got {short_repr(d['format'])}")
    if not isinstance(d["robot"], str) or not d["robot"]:
        r.fail("robot", f"expected a robot name, got {kind(d['robot'])} {short_repr(d['robot'])}")
    n = r.integer("joints", d["joints"], 1)
    h = r.integer("harmonics", d["harmonics"], 1)
    if n > 1000 or h > 10_000:
        r.fail("joints" if n > 1000 else "harmonics", "implausibly large")
    w = r.number("base_frequency", d["base_frequency"], positive=True)
    q0 = r.vector("q0", d["q0"], n)
    a = r.matrix("a", d["a"], n, h)
    b = r.matrix("b", d["b"], n, h)
    lim = r.mapping("limits", d["limits"], LIMIT_KEYS)
    limits = Limits(**{key: r.vector(f"limits.{key}", lim[key], n, positive=True) for key in LIMIT_KEYS})
    samples = r.integer("samples", d["samples"], 1)
    seed = r.integer("seed", d["seed"], 0)
    if d["criterion"] not in CRITERIA:
        r.fail("criterion", f"expected one of {', '.join(CRITERIA)}, got {short_repr(d['criterion'])}")
    cond = r.number("condition_number", d["condition_number"], minimum=1.0)
    scaled = r.number("scaled_condition_number", d["scaled_condition_number"], minimum=1.0)
    start = r.number("start_condition_number", d["start_condition_number"], minimum=1.0)
    return Excitation(
        robot=d["robot"],
        base_frequency=w,
        q0=q0,
        a=a,
        b=b,
        limits=limits,
        samples=samples,
        seed=seed,
        criterion=d["criterion"],
        condition_number=cond,
        scaled_condition_number=scaled,
        start_condition_number=start,
    )


__all__ = ["DesignError", "Excitation", "ExcitationError", "Limits", "default_limits", "design", "random_start"]
