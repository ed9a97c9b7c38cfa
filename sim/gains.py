"""Design-time resolution of a scenario's gains and targets (evaluated once).

K_d from the damping designs of derive.gain_design uses M(q0) of the
generated model; a Cartesian target given as a joint target is x_d = FK(q_d)
of the generated model (the report's Task 16 gives joint targets to a
translational controller). check_sampled_limits refuses, before the run,
damping that the loop's held torque or its RK4 steps cannot take. Nothing
here runs inside the loop.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from derive.gain_design import damping_sqrt_design, damping_symmetric_design

from .scenario import (
    CARTESIAN_CONTROLLERS,
    GAIN_INPUTS,
    INPUT_KEYS,
    Controller,
    DampingDesign,
    Scenario,
    ScenarioError,
)

DESIGNS = {"sqrt_damping": damping_sqrt_design, "symmetric_damping": damping_symmetric_design}


@dataclass(frozen=True)
class ResolvedGains:
    """Every number the C loop needs, as arrays (None where unused)."""

    controller: str
    q_d: np.ndarray | None
    x_d: np.ndarray | None
    K_p: np.ndarray | None
    K_d: np.ndarray | None
    K: np.ndarray | None
    D: np.ndarray | None
    D_null: np.ndarray | None
    k_s: float
    m_threshold: float
    eps: float
    lam: float
    K_I: np.ndarray | None
    friction: np.ndarray | None  # operational_space_control: the joint friction it compensates
    R_d: np.ndarray | None = None  # spatial arms: the tool's target orientation (3 x 3)


def resolve(scenario: Scenario, model) -> ResolvedGains:
    """model provides mass_matrix(q) -> (n, n) and fk(q) -> (3,) from the generated code."""
    c: Controller = scenario.controller
    k_d = c.K_d
    if isinstance(k_d, DampingDesign):
        try:
            with warnings.catch_warnings():
                # scipy's sqrtm only warns on a singular M0^-1 K_p: its root is then unreliable.
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                k_d = DESIGNS[k_d.method](np.asarray(model.mass_matrix(scenario.q0)), c.K_p, k_d.zeta)
        except (ValueError, np.linalg.LinAlgError, scipy.linalg.LinAlgWarning) as exc:
            raise ScenarioError(
                scenario.path, "controller.K_d.design", f"{k_d.method} cannot be designed at q0: {exc}"
            ) from None
    x_d, r_d = c.x_d, c.R_d
    if c.type in CARTESIAN_CONTROLLERS and x_d is None:
        if scenario.spatial:  # fk gives (position, R)
            position, rotation = model.fk(c.q_d)
            x_d, r_d = np.asarray(position), np.asarray(rotation).reshape(3, 3)
        else:
            x_d = np.asarray(model.fk(c.q_d))[:2]
    return ResolvedGains(
        controller=c.type,
        q_d=c.q_d,
        x_d=x_d,
        K_p=c.K_p,
        K_d=k_d,
        K=c.K,
        D=c.D,
        D_null=c.D_null,
        k_s=c.k_s,
        m_threshold=c.m_threshold,
        eps=c.eps,
        lam=c.lam,
        K_I=scenario.observer_gain,
        friction=(
            None
            if c.type != "operational_space_control"
            else scenario.joint_damping
            if c.friction is None
            else c.friction
        ),
        R_d=r_d,
    )


# --- the sampled damping limit, checked before a run -------------------------
#
# The controller's torque is computed once per step and held over it
# (sim/csrc/sim_loop.c), so its damping part -K_eff dq acts on the speed of the
# step's start: over one step dq' = (I - dt M^-1 K_eff) dq. That shrinks the
# speed only while every eigenvalue l of M^-1 K_eff has |1 - dt l| < 1, i.e.
# dt l < 2 for real l: beyond it the speed overshoots, flips sign and grows
# every step, however small the stiffness. The plant's own joint friction and
# the wall are evaluated in every RK4 stage instead; they are bound by RK4's
# stability region (dt l < 2.785 on the negative real axis).

SAMPLED_LIMIT = 2.0
RK4_REAL_LIMIT = 2.785293563  # |1 - x + x^2/2 - x^3/6 + x^4/24| = 1
_ROUNDING = 1e-9  # growth factors within it of 1 are marginal (zero modes), not unstable


@dataclass(frozen=True)
class DampingTerm:
    """One gain's damping as the joints feel it at q: tau = -matrix dq."""

    field: str  # the scenario field, e.g. "controller.D"
    expression: str  # how it reaches the joints, e.g. "J^T D J"
    matrix: np.ndarray  # n x n
    gain: np.ndarray  # the gain as given (for the largest value that passes)


# The laws whose damping terms are written out below (readable expressions in the messages); any other
# controller of the manifest gets them from its generated function (law_damping_terms).
KNOWN_DAMPING_LAWS = (
    "gravity_compensation", "joint_pd", "joint_pd_uncompensated", "cartesian_impedance", "complete_control",
    "complete_control_static", "complete_control_report", "operational_space_control",
)  # fmt: skip
# Central differences are exact for the laws' dq-dependence (affine in dq, plus C(q, dq) dq and
# Jdot(q, dq) dq, quadratic, whose contributions cancel): a unit step keeps rounding smallest.
_DQ_STEP = 1.0
_NO_DAMPING = 1e-12  # relative: a gain's term below it is rounding, not damping


def law_damping(model, gains: ResolvedGains, q, only: str | None) -> np.ndarray:
    """-d tau/d dq at (q, dq = 0) of the generated law gains.controller, with every gain input other
    than `only` (GAIN_INPUTS) set to zero; other inputs as resolved (b: the friction it compensates)."""
    fn = model.functions[gains.controller]
    n = model.n

    def value(arg: dict, dq):
        name = arg["name"]
        if name == "q":
            return np.asarray(q, dtype=float)
        if name == "dq":
            return dq
        if name in GAIN_INPUTS:
            given = getattr(gains, name)
            return given if name == only and given is not None else np.zeros(arg["shape"])
        given = getattr(gains, INPUT_KEYS.get(name, name))
        if given is None:
            raise ValueError(f"{gains.controller}: input {name} has no value for the damping check")
        return given

    columns = []
    for j in range(n):
        step = np.zeros(n)
        step[j] = _DQ_STEP
        up = np.asarray(getattr(model, gains.controller)(*(value(a, step) for a in fn["inputs"])))
        down = np.asarray(getattr(model, gains.controller)(*(value(a, -step) for a in fn["inputs"])))
        columns.append(-(up - down) / (2 * _DQ_STEP))
    return np.column_stack(columns)


def law_damping_terms(model, gains: ResolvedGains, q) -> list[DampingTerm]:
    """One term per gain input of the law: what that gain adds to -d tau/d dq (the others zero)."""
    fn = model.functions[gains.controller]
    gains_given = [
        a["name"] for a in fn["inputs"] if a["name"] in GAIN_INPUTS and getattr(gains, a["name"]) is not None
    ]
    if not gains_given:
        return []
    base = law_damping(model, gains, q, None)
    adds = {g: law_damping(model, gains, q, g) - base for g in gains_given}
    # A gain acting on q only (K_p, K) adds nothing but rounding of the unit-step differences.
    floor = _NO_DAMPING * (1.0 + max(float(np.max(np.abs(m))) for m in [base, *adds.values()]))
    return [
        DampingTerm(f"controller.{g}", f"(-d tau/d dq from {g})", m, np.asarray(getattr(gains, g)))
        for g, m in adds.items()
        if float(np.max(np.abs(m))) > floor
    ]


def damping_terms(scenario: Scenario, model, gains: ResolvedGains, q) -> list[DampingTerm]:
    """The held torque's damping terms at q, one per gain of the controller."""
    c = gains.controller
    terms = []
    # A spatial arm's laws have a 6-row task: their terms come from the generated functions.
    generic = c not in KNOWN_DAMPING_LAWS or scenario.spatial
    if generic and c in getattr(model, "functions", {}):  # "none" has no function
        if gains.friction is None:  # a law taking b compensates the plant's friction unless given (sim/run.py)
            own = scenario.controller.friction
            gains = replace(gains, friction=scenario.joint_damping if own is None else own)
        terms = law_damping_terms(model, gains, q)
    elif c in ("joint_pd", "joint_pd_uncompensated"):
        terms.append(DampingTerm("controller.K_d", "K_d", np.asarray(gains.K_d), np.asarray(gains.K_d)))
    elif c in CARTESIAN_CONTROLLERS:
        jt = np.asarray(model.jacobian(q))[:2]
        if c == "operational_space_control":
            m = np.asarray(model.mass_matrix(q))
            # Lambda = (J M^-1 J^T + lam^2 I)^-1: the law scales D by the task-space inertia.
            gram = jt @ np.linalg.solve(m, jt.T) + gains.lam**2 * np.eye(2)
            if np.linalg.cond(gram) < 1e12:
                terms.append(
                    DampingTerm("controller.D", "J^T Lambda D J", jt.T @ np.linalg.solve(gram, gains.D) @ jt, gains.D)
                )
        else:
            terms.append(DampingTerm("controller.D", "J^T D J", jt.T @ gains.D @ jt, gains.D))
        if gains.D_null is not None:
            projector = (
                model.nullspace_projector(q, gains.lam)
                if c in ("complete_control", "operational_space_control")
                else model.nullspace_projector_static(q, gains.lam)
            )
            terms.append(
                DampingTerm("controller.D_null", "N D_null", np.asarray(projector) @ gains.D_null, gains.D_null)
            )
    return [t for t in terms if np.all(np.isfinite(t.matrix)) and np.any(t.matrix != 0)]


def _sampled_growth(minv: np.ndarray, total: np.ndarray, dt: float) -> float:
    """max |1 - dt l| over the eigenvalues l of M^-1 K_eff: a held damping is stable while it is <= 1."""
    return float(np.max(np.abs(1.0 - dt * np.linalg.eigvals(minv @ total))))


def _rk4_growth(z: np.ndarray) -> float:
    """max |R(z)| of classic RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24."""
    return float(np.max(np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)))


def _largest_scale(passes, hi: float = 1.0) -> float:
    """The largest s in [0, hi] with passes(s), for passes monotone (true at 0): bisection to 1e-4."""
    lo = 0.0
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
        if hi - lo <= 1e-4 * hi:
            break
    return lo


def _describe(field: str, gain, scale: float) -> str:
    """'the largest D that passes there is 37.2' (scalar gains), else the factor on the given matrix."""
    name = field.rsplit(".", 1)[-1]
    g = np.atleast_2d(np.asarray(gain, dtype=float))
    if g.shape[0] == g.shape[1] and np.array_equal(g, g[0, 0] * np.eye(g.shape[0])):
        return f"the largest {name} that passes there is {g[0, 0] * scale:.4g}"
    return f"{name} passes there scaled by at most {scale:.4g}"


def _check_points(scenario: Scenario, gains: ResolvedGains) -> list[tuple[str, np.ndarray]]:
    points = [("q0", scenario.q0)]
    if gains.q_d is not None:
        points.append(("the target q_d", gains.q_d))
    return points


def check_sampled_limits(scenario: Scenario, model, gains: ResolvedGains, points=None) -> None:
    """Raise ScenarioError naming the gain that breaks the sampled damping limit at
    q0 or at the target configuration (or at `points`: (label, q) pairs), or the
    wall / joint friction that breaks RK4's; the message gives the largest value
    that passes there."""
    dt = scenario.dt
    for where, q in points or _check_points(scenario, gains):
        m = np.asarray(model.mass_matrix(q))
        minv = np.linalg.inv(m)
        terms = damping_terms(scenario, model, gains, q)
        total = sum((t.matrix for t in terms), np.zeros_like(m))
        if terms and _sampled_growth(minv, total, dt) > 1.0 + _ROUNDING:
            # Blame the term that alone comes closest to the limit; the others stay as given.
            worst = max(terms, key=lambda t: float(np.max(np.abs(np.linalg.eigvals(minv @ t.matrix)))))
            rest = total - worst.matrix
            rate = dt * float(np.max(np.abs(np.linalg.eigvals(minv @ total))))
            if _sampled_growth(minv, rest, dt) <= 1.0 + _ROUNDING:
                scale = _largest_scale(lambda s: _sampled_growth(minv, rest + s * worst.matrix, dt) <= 1.0 + _ROUNDING)
                largest = _describe(worst.field, worst.gain, scale)
            else:
                largest = "the other damping gains break it alone"
            raise ScenarioError(
                scenario.path,
                worst.field,
                f"breaks the sampled damping limit at {where}: dt * lambda_max(M^-1 {worst.expression}"
                f"{' + the others' if len(terms) > 1 else ''}) = {rate:.3g}, which must stay below "
                f"{SAMPLED_LIMIT:g}: the torque is held over each step of {dt:g} s, so this damping overshoots "
                f"and the speed grows every step; {largest}",
            )
        _check_plant(scenario, model, q, minv, where)


def _check_plant(scenario: Scenario, model, q, minv: np.ndarray, where: str) -> None:
    """The plant's own damping (joint friction, the wall) against RK4's stability region."""
    dt = scenario.dt
    friction = np.diag(scenario.joint_damping)
    rate = dt * float(np.max(np.abs(np.linalg.eigvals(minv @ friction))))
    if rate > RK4_REAL_LIMIT:
        scale = RK4_REAL_LIMIT / rate
        raise ScenarioError(
            scenario.path,
            "joint_damping",
            f"breaks RK4's stability limit at {where}: dt * lambda_max(M^-1 B) = {rate:.3g}, which "
            f"must stay below {RK4_REAL_LIMIT:.4g}; the joint friction passes there scaled by at most "
            f"{scale:.4g}",
        )
    w = scenario.wall
    if w is None:
        return
    # In contact the TCP's normal motion is one mode, x'' = -a (k x + c x') with a = w^T M^-1 w, w = J^T n.
    jt = np.asarray(model.jacobian(q))[:2]
    normal_jac = jt.T @ w.normal
    a = float(normal_jac @ minv @ normal_jac)

    def growth(k, c):
        return _rk4_growth(dt * np.roots([1.0, a * c, a * k]).astype(complex))

    if growth(w.stiffness, w.damping) <= 1.0 + _ROUNDING:
        return
    if growth(0.0, w.damping) > 1.0 + _ROUNDING:
        scale = _largest_scale(lambda s: growth(w.stiffness, s * w.damping) <= 1.0 + _ROUNDING)
        field, value, what = "wall.damping", w.damping * scale, f"dt * c a = {dt * w.damping * a:.3g}"
    else:
        scale = _largest_scale(lambda s: growth(s * w.stiffness, w.damping) <= 1.0 + _ROUNDING)
        field, value, what = (
            "wall.stiffness",
            w.stiffness * scale,
            f"dt * sqrt(k a) = {dt * np.sqrt(w.stiffness * a):.3g}",
        )
    raise ScenarioError(
        scenario.path,
        field,
        f"breaks RK4's stability limit for the contact at {where} (a = w^T M^-1 w = {a:.3g} per kg, "
        f"{what}): the wall's spring-damper is integrated by the RK4 stages and would grow every "
        f"step; the largest {field.split('.')[1]} that passes there is {value:.4g}",
    )
