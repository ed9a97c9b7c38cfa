"""The functions to emit: name, ordered inputs and outputs with shapes, docs.

Built from a derived Model; every target (C, numpy, CasADi) prints the same
list, so names, argument order and shapes agree everywhere. Argument order:
state (q, dq, tau, ...), then targets and gains, then (in the targets) the
robot parameters, then outputs. Entries are row-major.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import sympy as sp

from armgen.paths import source_relative

from .. import regressor
from ..model import Model
from ..robot import Robot
from .dag import symbols_in
from .structure import FORCE, INERTIA, SOLVE


@dataclass(frozen=True)
class Arg:
    """One input or output array (or scalar) of an emitted function."""

    name: str
    shape: tuple[int, ...]  # () scalar, (n,) vector, (rows, cols) matrix
    doc: str  # what it holds, with units
    labels: tuple[str, ...]  # meaning of each row-major entry
    # inputs: the symbols; outputs: the expressions. Kept out of repr: printing
    # the expression trees takes minutes (e.g. in a failing test's traceback).
    values: tuple[sp.Expr, ...] = field(repr=False)
    in_state: bool = False  # held in the caller-owned observer state
    structure: str | None = None  # outputs: chain rewrite before CSE (structure.FORCE / INERTIA / SOLVE)
    system: tuple = field(default=(), repr=False)  # SOLVE outputs: (A entries, b entries), values = A^-1 b

    @property
    def size(self) -> int:
        out = 1
        for d in self.shape:
            out *= d
        return out

    @property
    def is_scalar(self) -> bool:
        return self.shape == ()


@dataclass(frozen=True)
class Regulariser:
    """A scalar input that keeps a division finite; Python defaults it."""

    arg: str
    default: float
    how: str  # one line: what it regularises and why it is finite


@dataclass(frozen=True)
class FunctionSpec:
    name: str
    doc: str
    inputs: tuple[Arg, ...]
    outputs: tuple[Arg, ...]
    regularisers: tuple[Regulariser, ...] = ()
    uses_state: bool = False  # takes / updates the observer state struct
    # A joint-torque law a simulator or firmware can run as its controller (the
    # manifest's controller table lists these in spec order, codes from 1).
    controller: bool = False
    # Controllers with a task part: (function, inputs zeroed) whose torque is the
    # law without its nullspace terms (the simulator's tau_task column).
    task: tuple[str, tuple[str, ...]] | None = None
    # The trig form the lowering must use ("direct", "joint"); None: the cheaper one (cse.lower).
    trig: str | None = None
    # Named intermediates the outputs are written in (a spatial chain's recursive program,
    # derive/spatial/program.py), in evaluation order; lowered with the outputs, unused ones dropped.
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...] = field(default=(), repr=False)

    def input(self, name: str) -> Arg:
        return next(a for a in self.inputs if a.name == name)


@dataclass(frozen=True)
class ParamField:
    """One robot parameter: its symbol, struct field and index, exact value."""

    symbol: sp.Symbol
    group: str  # length, mass, com, inertia, gravity
    index: int | None  # link index, None for gravity
    value: sp.Rational


@dataclass(frozen=True)
class Identification:
    """The regressor's parameter vector and this robot's base parameters (derive/regressor.py)."""

    names: tuple[str, ...]  # theta, 6n entries
    units: tuple[str, ...]
    meanings: tuple[str, ...]
    values: tuple[sp.Rational, ...]  # theta of the robot file (fc = fo = 0)
    base: regressor.BaseParameters


@dataclass(frozen=True)
class Selection:
    """The functions a reduced module was asked for, and those added because the emission needs them."""

    requested: tuple[str, ...]  # as given, in spec order
    added: tuple[tuple[str, str], ...] = ()  # (function, why), in spec order


@dataclass(frozen=True)
class ModuleSpec:
    """Everything one robot's generated code contains."""

    robot: str  # C identifier from the robot file
    source: str  # robot file path as given
    n: int
    params: tuple[ParamField, ...]
    functions: tuple[FunctionSpec, ...]
    dq: tuple[sp.Symbol, ...]  # joint-rate symbols (for the chain rewrite)
    identification: Identification | None = None
    param_groups: tuple[tuple[str, str], ...] = field(
        default=(
            ("length", "link lengths l_i (m)"),
            ("mass", "link masses m_i (kg)"),
            ("com", "joint-to-centre-of-mass distances r_i (m)"),
            ("inertia", "link inertias about the centre of mass I_i (kg m^2)"),
        )
    )
    gravity_axis: str = "-y"  # the base-frame direction gravity g0 acts along
    # The program every function's definitions are slices of (a spatial chain's), lowered once per build
    # (shared_lowering.py); empty for planar arms.
    program: tuple[tuple[sp.Symbol, sp.Expr], ...] = field(default=(), repr=False)
    # A reduced module (select_functions): what was asked for and what came with it; None: every function.
    selection: Selection | None = None

    @property
    def gravity_doc(self) -> str:
        return f"g0, along {self.gravity_axis} (m/s^2)"

    @property
    def param_values(self) -> dict[sp.Symbol, sp.Rational]:
        return {f.symbol: f.value for f in self.params}


# ------------------------------------------------------------ selection


class SelectionError(ValueError):
    """A function selection names a function the spec does not have; the message is one line."""


def _needs(module: ModuleSpec, fn: FunctionSpec) -> list[tuple[str, str]]:
    """(function, why) that the emission of ``fn`` needs besides ``fn`` itself."""
    out = []
    if fn.task is not None and fn.task[0] != fn.name:
        out.append((fn.task[0], f"the task part of {fn.name} (the controller table names it)"))
    if fn.uses_state:  # the observer's state is started by one function and advanced by the other
        for other in module.functions:
            if other.uses_state and other.name != fn.name:
                out.append((other.name, f"the observer's state: {fn.name} comes with {other.name}"))
    return out


def select_functions(module: ModuleSpec, names) -> ModuleSpec:
    """``module`` with only the named functions (kept in spec order) and what their emission needs:
    a controller's task function (the manifest's controller table names it) and both observer functions
    when one is named (the state is started by observer_init and advanced by observer_step); each
    addition is recorded in ``selection.added``. The ``_sc`` and batch entries of a kept function follow
    it (the targets derive them from the spec). A spatial module's program keeps only the lines the kept
    functions read, so the shared lowering does only their work. Raises SelectionError (one line, the
    unknown names and the valid ones) for a name the spec does not have."""
    names = [name.strip() for name in names if name.strip()]
    valid = [fn.name for fn in module.functions]
    unknown = [name for name in names if name not in valid]
    if unknown:
        hints = [
            f"{name} (the _sc entry of {name[:-3]}: select {name[:-3]})"
            if name.endswith("_sc") and name[:-3] in valid
            else f"{name} (the batch entry of {name[:-6]}: select {name[:-6]})"
            if name.endswith("_batch") and name[:-6] in valid
            else name
            for name in unknown
        ]
        raise SelectionError(
            f"unknown function{'s' if len(unknown) > 1 else ''} {', '.join(hints)} for robot {module.robot}; "
            f"valid: {', '.join(valid)}"
        )
    if not names:
        raise SelectionError(f"no function named; valid for robot {module.robot}: {', '.join(valid)}")
    by_name = {fn.name: fn for fn in module.functions}
    keep = set(names)
    added: dict[str, str] = {}
    pending = list(dict.fromkeys(names))
    while pending:
        for need, why in _needs(module, by_name[pending.pop()]):
            if need not in keep:
                keep.add(need)
                added[need] = why
                pending.append(need)
    functions = tuple(fn for fn in module.functions if fn.name in keep)
    program = module.program
    if program:
        read = {sym for fn in functions for sym, _ in fn.definitions}
        program = tuple(line for line in program if line[0] in read)
    selection = Selection(
        requested=tuple(name for name in valid if name in set(names)),
        added=tuple((name, added[name]) for name in valid if name in added),
    )
    reduced = replace(module, functions=functions, program=program, selection=selection)
    check_inputs_cover_outputs(reduced)
    check_controller_tasks(reduced)
    return reduced


# ---------------------------------------------------------------- helpers


def display_path(source: str) -> str:
    """The robot file as named in generated files: relative to armgen's source root (the repository, or
    the installed package's data) when inside it, else its file name, so output never depends on the cwd."""
    return source_relative(source)


def _flat(m) -> tuple[sp.Expr, ...]:
    if isinstance(m, sp.MatrixBase):
        return tuple(m[i, j] for i in range(m.rows) for j in range(m.cols))
    return (m,)


def _vector_labels(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}{i + 1}" for i in range(n))


def _matrix_labels(prefix: str, rows: int, cols: int) -> tuple[str, ...]:
    return tuple(f"{prefix}({i + 1},{j + 1})" for i in range(rows) for j in range(cols))


def _vec(name, doc, values, labels=None, structure=None) -> Arg:
    values = _flat(values)
    return Arg(name, (len(values),), doc, labels or _vector_labels(name, len(values)), values, structure=structure)


def _mat(name, doc, m: sp.Matrix, labels=None, structure=None) -> Arg:
    return Arg(
        name, (m.rows, m.cols), doc, labels or _matrix_labels(name, m.rows, m.cols), _flat(m), structure=structure
    )


def _scalar(name, doc, value) -> Arg:
    return Arg(name, (), doc, (name,), (value,))


# ------------------------------------------------------------- the spec

LAM_DEFAULT = 1e-3  # m: damping of the 2x2 Gram matrices; error ~ (lam / sigma_min)^2 away from singularities
EPS_GRADIENT_DEFAULT = 1e-6  # m^2: smoothing of sqrt(m^2 + eps^2)
EPS_AVOIDANCE_DEFAULT = 1e-6  # m^4: added to m^2, the report's 1e-6 (Task 17)


def build_spec(model: Model, robot: Robot) -> ModuleSpec:
    """The function list for one robot (report-only functions for 3 links)."""
    n = model.n
    if robot.dof != n:
        raise ValueError(f"robot {robot.name} has {robot.dof} links, model has {n}")
    e, s, k = model.expr, model.state, model.gains

    q = _vec("q", "joint angles (rad)", s.q)
    dq = _vec("dq", "joint velocities (rad/s)", s.dq)
    tau_in = _vec("tau", "applied joint torques (N m)", s.tau)
    q_d = _vec("q_d", "joint target (rad)", k.q_d)
    k_p = _mat("K_p", "joint stiffness (N m/rad)", k.k_p)
    k_d = _mat("K_d", "joint damping (N m s/rad)", k.k_d)
    x_d = _vec("x_d", "TCP position target [x, y] (m)", k.x_d, ("x_d", "y_d"))
    k_t = _mat("K", "Cartesian stiffness (N/m), rows/cols x, y", k.k_t)
    d_t = _mat("D", "Cartesian damping (N s/m), rows/cols x, y", k.d_t)
    d_null = _mat("D_null", "nullspace joint damping (N m s/rad)", k.d_null)
    k_s = _scalar("k_s", "singularity-avoidance gain (N m^5, U = k_s / (2 (m^2 + eps)))", k.k_s)
    m_thr = _scalar("m_threshold", "manipulability below which avoidance acts (m^2)", k.m_threshold)
    eps_grad = _scalar("eps", "smoothing of sqrt(m^2 + eps^2) (m^2)", k.eps)
    eps_avoid = _scalar("eps", "regulariser added to m^2 (m^4)", k.eps)
    lam = _scalar("lam", "damping of the 2x2 Gram matrix inverse (m)", k.lam)
    friction = _vec("b", "joint viscous friction the law compensates, tau_f = -b_i dq_i (N m s/rad)", k.b)
    k_i = _mat("K_I", "observer gain (1/s)", k.k_i)
    dt = _scalar("dt", "observer step (s)", k.dt)
    sigma_in = Arg(
        "sigma",
        (n,),
        "observer integral state p(0) + int(...) (N m s)",
        _vector_labels("sigma", n),
        _flat(model.sigma),
        in_state=True,
    )
    tau_hat_in = Arg(
        "tau_hat",
        (n,),
        "external torque estimate (N m)",
        _vector_labels("tau_hat", n),
        _flat(model.tau_hat),
        in_state=True,
    )

    joints = [f"q{i + 1}" for i in range(n)]
    pose_labels = ("x (m)", "y (m)", "phi = q1+...+qn (rad)")
    jac_labels = tuple(f"d{r}/d{c}" for r in ("x", "y", "phi") for c in joints)
    jdot_labels = tuple(f"d/dt d{r}/d{c}" for r in ("x", "y", "phi") for c in joints)
    tau_doc = "joint torque command (N m)"

    def tau_out(values, doc=tau_doc):
        return _vec("tau", doc, values)

    lam_static = Regulariser(
        "lam",
        LAM_DEFAULT,
        "inverts Jt Jt^T + lam^2 I, its determinant a sum of non-negative terms >= lam^4; "
        "finite for lam > 0, exact for lam = 0 away from singularities",
    )
    lam_dynamic = Regulariser(
        "lam",
        LAM_DEFAULT,
        "inverts Jt M^-1 Jt^T + lam^2 I; finite for lam > 0, exact for lam = 0 away from singularities",
    )
    eps_grad_reg = Regulariser(
        "eps",
        EPS_GRADIENT_DEFAULT,
        "differentiates sqrt(m^2 + eps^2); finite for eps > 0, equals dm/dq for eps = 0 where m > 0",
    )
    eps_avoid_reg = Regulariser(
        "eps",
        EPS_AVOIDANCE_DEFAULT,
        "divides by (m^2 + eps)^2 with m^2 >= 0 a sum of squares, finite for both signs of sin q2 when eps > 0 (docs/errata.md erratum 5)",
    )

    f = []

    def add(name, doc, inputs, outputs, regs=(), uses_state=False, controller=False, task=None, trig=None):
        f.append(
            FunctionSpec(name, doc, tuple(inputs), tuple(outputs), tuple(regs), uses_state, controller, task, trig)
        )

    add(
        "fk", "TCP pose [x, y, phi] of the tip of the last link.", [q], [_vec("pose", "TCP pose", e["fk"], pose_labels)]
    )
    add(
        "jacobian",
        "Pose Jacobian d[x, y, phi]/dq (rows x, y, phi).",
        [q],
        [_mat("J", "pose Jacobian (m/rad; row phi unitless)", e["jacobian"], jac_labels)],
    )
    add(
        "fk_jacobian",
        "TCP pose and pose Jacobian in one call (one joint CSE: J reuses the pose's terms; extension).",
        [q],
        [
            _vec("pose", "TCP pose", e["fk"], pose_labels),
            _mat("J", "pose Jacobian (m/rad; row phi unitless)", e["jacobian"], jac_labels),
        ],
    )
    add(
        "jacobian_dot",
        "Time derivative of the pose Jacobian along dq.",
        [q, dq],
        [_mat("Jdot", "d/dt of the pose Jacobian (m/(rad s))", e["jacobian_dot"], jdot_labels)],
    )
    add(
        "tcp_velocity",
        "TCP velocity J(q) dq = [dx, dy, dphi].",
        [q, dq],
        [_vec("velocity", "TCP velocity", e["tcp_velocity"], ("dx (m/s)", "dy (m/s)", "dphi (rad/s)"))],
    )
    add(
        "mass_matrix",
        "Joint-space inertia matrix M(q) (symmetric positive definite).",
        [q],
        [_mat("M", "inertia matrix (kg m^2)", e["mass_matrix"], structure=INERTIA)],
    )
    add(
        "coriolis_matrix",
        "Coriolis matrix C(q, dq) from the Christoffel symbols of M; M dot - 2 C is skew.",
        [q, dq],
        [_mat("C", "Coriolis matrix (kg m^2/s)", e["coriolis_matrix"])],
    )
    c_dq = (e["coriolis_matrix"] * s.dq).applyfunc(sp.expand)
    add(
        "coriolis_torque",
        "Coriolis and centrifugal torque C(q, dq) dq.",
        [q, dq],
        [_vec("c", "C(q, dq) dq (N m)", c_dq, structure=FORCE)],
    )
    add(
        "gravity_torque",
        "Gravity torque g(q) = dV/dq (gravity along -y).",
        [q],
        [_vec("g", "gravity torque (N m)", e["gravity_torque"], structure=FORCE)],
    )
    add(
        "mass_coriolis_gravity",
        "M(q), C(q, dq) dq and g(q) in one call (one joint CSE).",
        [q, dq],
        [
            _mat("M", "inertia matrix (kg m^2)", e["mass_matrix"], structure=INERTIA),
            _vec("c", "C(q, dq) dq (N m)", c_dq, structure=FORCE),
            _vec("g", "gravity torque (N m)", e["gravity_torque"], structure=FORCE),
        ],
    )
    # Everything a model-based controller reads at one state, for callers that start from q: one sincos
    # per joint, every angle sum by angle addition (the _sc entries' arithmetic behind n libm calls).
    add(
        "model_terms",
        "TCP pose, pose Jacobian, M(q), C(q, dq) dq and g(q) in one call "
        "(one joint CSE, one sin/cos per joint; extension).",
        [q, dq],
        [
            _vec("pose", "TCP pose", e["fk"], pose_labels),
            _mat("J", "pose Jacobian (m/rad; row phi unitless)", e["jacobian"], jac_labels),
            _mat("M", "inertia matrix (kg m^2)", e["mass_matrix"], structure=INERTIA),
            _vec("c", "C(q, dq) dq (N m)", c_dq, structure=FORCE),
            _vec("g", "gravity torque (N m)", e["gravity_torque"], structure=FORCE),
        ],
        trig="joint",
    )
    add(
        "momentum",
        "Generalised momentum M(q) dq.",
        [q, dq],
        [_vec("momentum", "generalised momentum (N m s)", e["momentum"], structure=FORCE)],
    )
    add(
        "forward_dynamics",
        "Joint acceleration M^-1 (tau - C dq - g) of the rigid-body model (no friction).",
        [q, dq, tau_in],
        [
            Arg(
                "ddq",
                (n,),
                "joint accelerations (rad/s^2)",
                _vector_labels("ddq", n),
                tuple(e["forward_dynamics"]),
                structure=SOLVE,
                system=(tuple(e["mass_matrix"]), tuple(e["forward_dynamics_rhs"])),
            )
        ],
    )
    add(
        "manipulability",
        "Exact manipulability sqrt(det(Jt Jt^T)) of the 2 x n translational Jacobian (Cauchy-Binet).",
        [q],
        [_scalar("m", "manipulability (m^2)", e["manipulability"])],
    )
    if n == 3:
        add(
            "manipulability_report",
            "The report's closed form l1 l2 |sin q2| (Problem 2.5.5; a two-link measure, docs/errata.md erratum 4).",
            [q],
            [_scalar("m", "manipulability (m^2)", e["manipulability_report"])],
        )
    add(
        "manipulability_gradient",
        "Gradient d/dq sqrt(m^2 + eps^2) of the exact manipulability.",
        [q, eps_grad],
        [_vec("grad", "gradient (m^2/rad)", e["manipulability_gradient"])],
        [eps_grad_reg],
    )
    add(
        "pseudo_inverse",
        "Damped pseudo-inverse Jt^T (Jt Jt^T + lam^2 I)^-1 of the translational Jacobian.",
        [q, lam],
        [
            _mat(
                "Jpinv",
                "pseudo-inverse, n x 2 (1/m)",
                e["pseudo_inverse"],
                tuple(f"Jpinv({i + 1},{c})" for i in range(n) for c in ("x", "y")),
            )
        ],
        [lam_static],
    )
    add(
        "nullspace_projector",
        "Dynamically consistent projector I - Jt^T (Jt M^-1 Jt^T + lam^2 I)^-1 Jt M^-1 (Problem 2.5.1).",
        [q, lam],
        [_mat("N", "projector (unitless)", e["nullspace_projector"])],
        [lam_dynamic],
    )
    add(
        "nullspace_projector_static",
        "Static projector I - Jt^T Jpinv^T (Problem 2.5.7).",
        [q, lam],
        [_mat("N", "projector (unitless)", e["nullspace_projector_static"])],
        [lam_static],
    )
    add(
        "gravity_compensation",
        "tau = g(q) (Task 4).",
        [q],
        [_vec("tau", tau_doc, e["gravity_compensation"], structure=FORCE)],
        controller=True,
    )
    add(
        "joint_pd",
        "tau = -K_p (q - q_d) - K_d dq + g(q) (Problem 2.2.1 with gravity compensation).",
        [q, dq, q_d, k_p, k_d],
        [tau_out(e["joint_pd"])],
        controller=True,
    )
    add(
        "joint_pd_uncompensated",
        "tau = -K_p (q - q_d) - K_d dq, no gravity compensation (Task 6).",
        [q, dq, q_d, k_p, k_d],
        [tau_out(e["joint_pd_uncompensated"])],
        controller=True,
    )
    add(
        "cartesian_impedance",
        "tau = Jt^T (-K (x - x_d) - D dx) + g(q) (Problem 2.3.4 with gravity compensation).",
        [q, dq, x_d, k_t, d_t],
        [tau_out(e["cartesian_impedance"])],
        controller=True,
    )
    add(
        "nullspace_damping",
        "tau = -N D_null dq with the dynamically consistent projector (Problem 2.5.3).",
        [q, dq, d_null, lam],
        [tau_out(e["nullspace_damping"])],
        [lam_dynamic],
    )
    add(
        "nullspace_damping_static",
        "tau = -N D_null dq with the static projector.",
        [q, dq, d_null, lam],
        [tau_out(e["nullspace_damping_static"])],
        [lam_static],
    )
    add(
        "singularity_avoidance",
        "tau = -dU/dq, U = k_s / (2 (m^2 + eps)) while m < m_threshold, exact m (Problem 2.5.6).",
        [q, k_s, m_thr, eps_avoid],
        [tau_out(e["singularity_avoidance"])],
        [eps_avoid_reg],
    )
    if n == 3:
        add(
            "singularity_avoidance_report",
            "As singularity_avoidance with the report's m = l1 l2 |sin q2|.",
            [q, k_s, m_thr, eps_avoid],
            [tau_out(e["singularity_avoidance_report"])],
            [eps_avoid_reg],
        )
    complete_inputs = [q, dq, x_d, k_t, d_t, d_null, k_s, m_thr, eps_avoid, lam]
    impedance_task = ("cartesian_impedance", ())  # the complete laws without N (...) terms
    add(
        "complete_control",
        "Impedance + g + N (-D_null dq) + N tau_avoid with the dynamic projector (Problem 2.5.7).",
        complete_inputs,
        [tau_out(e["complete_control"])],
        [eps_avoid_reg, lam_dynamic],
        controller=True,
        task=impedance_task,
    )
    add(
        "complete_control_static",
        "As complete_control with the static projector I - Jt^T Jpinv^T (the report's choice).",
        complete_inputs,
        [tau_out(e["complete_control_static"])],
        [eps_avoid_reg, lam_static],
        controller=True,
        task=impedance_task,
    )
    if n == 3:
        add(
            "complete_control_report",
            "The report's 2.5.7 as it simulates Task 17: static projector and m = l1 l2 |sin q2| "
            "(sign of the avoidance term and its regularisation corrected, errata 5 and 8).",
            complete_inputs,
            [tau_out(e["complete_control_report"])],
            [eps_avoid_reg, lam_static],
            controller=True,
            task=impedance_task,
        )
    add(
        "operational_space_control",
        "Operational-space law (extension, not in the report): "
        "Jt^T Lambda (K (x_d - x) - D dx - Jt' dq + Jt M^-1 (C dq + b dq)) + g - N D_null dq, "
        "Lambda = (Jt M^-1 Jt^T + lam^2 I)^-1; for lam = 0 the TCP follows x'' = K (x_d - x) - D dx "
        "whatever the nullspace does (erratum 12).",
        [q, dq, x_d, k_t, d_t, friction, d_null, lam],
        [tau_out(e["operational_space_control"])],
        [lam_dynamic],
        controller=True,
        task=("operational_space_control", ("D_null",)),
    )
    joint_nullspace_inputs = [q, dq, q_d, k_p, k_d, d_null, lam]
    joint_pd_task = ("joint_pd", ())  # the joint laws without their -N D_null dq term
    add(
        "joint_pd_nullspace_damping",
        "tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq with the dynamically consistent projector "
        "(Task 16 read in joint space: the joint PD of 2.2.1 plus the nullspace damping of 2.5.3).",
        joint_nullspace_inputs,
        [tau_out(e["joint_pd_nullspace_damping"])],
        [lam_dynamic],
        controller=True,
        task=joint_pd_task,
    )
    add(
        "joint_pd_nullspace_damping_static",
        "As joint_pd_nullspace_damping with the static projector I - Jt^T Jpinv^T.",
        joint_nullspace_inputs,
        [tau_out(e["joint_pd_nullspace_damping_static"])],
        [lam_static],
        controller=True,
        task=joint_pd_task,
    )

    ident = _identification(model, robot)
    _add_regressors(add, model, ident, q, dq)

    sigma_out = Arg(
        "sigma", (n,), sigma_in.doc, sigma_in.labels, _flat(e["observer_init_sigma"]), in_state=True, structure=FORCE
    )
    zero_out = Arg("tau_hat", (n,), tau_hat_in.doc, tau_hat_in.labels, (sp.Integer(0),) * n, in_state=True)
    add(
        "observer_init",
        "Start the momentum observer: sigma = p(q, dq), tau_hat = 0.",
        [q, dq],
        [sigma_out, zero_out],
        uses_state=True,
    )
    step_sigma = Arg("sigma", (n,), sigma_in.doc, sigma_in.labels, _flat(e["observer_step_sigma"]), in_state=True)
    step_tau_hat = Arg(
        "tau_hat", (n,), tau_hat_in.doc, tau_hat_in.labels, _flat(e["observer_step_tau_hat"]), in_state=True
    )
    add(
        "observer_step",
        "One explicit-Euler step: sigma += dt (tau + C^T dq - g + tau_hat); tau_hat = K_I (p - sigma).",
        [q, dq, tau_in, k_i, dt, sigma_in, tau_hat_in],
        [step_sigma, step_tau_hat],
        uses_state=True,
    )

    p = model.params
    values = p.values(robot)
    fields: list[ParamField] = []
    for group, syms in (("length", p.length), ("mass", p.mass), ("com", p.com), ("inertia", p.inertia)):
        fields.extend(ParamField(sym, group, i, values[sym]) for i, sym in enumerate(syms))
    fields.append(ParamField(p.gravity, "gravity", None, values[p.gravity]))
    module = ModuleSpec(
        robot=robot.name,
        source=display_path(robot.source),
        n=n,
        params=tuple(fields),
        functions=tuple(f),
        dq=tuple(s.dq),
        identification=ident,
    )
    check_inputs_cover_outputs(module)
    check_controller_tasks(module)
    return module


def _identification(model: Model, robot: Robot) -> Identification:
    reg = model.regressors
    assert reg is not None
    names = regressor.parameter_names(model.n)
    kinds = [regressor.parameter_kind(name) for name in names]
    base = regressor.base_parameters(reg, model.state.q, model.state.dq, model.params, model.params.values(robot))
    return Identification(
        names=names,
        units=tuple(regressor.UNITS[k] for k, _ in kinds),
        meanings=tuple(regressor.MEANING[k].format(i=i + 1) for k, i in kinds),
        values=tuple(sp.Rational(v.numerator, v.denominator) for v in regressor.parameter_vector(robot)),
        base=base,
    )


def _add_regressors(add, model: Model, ident: Identification, q: Arg, dq: Arg) -> None:
    """The identification functions: Y, Yp and Yh in full and in the base columns, and theta_b = K theta."""
    reg = model.regressors
    assert reg is not None
    n, names, base = model.n, ident.names, ident.base
    ddq = _vec("ddq", "joint accelerations (rad/s^2)", reg.ddq)
    theta = Arg("theta", (6 * n,), "dynamic parameters theta (docs/identification.md)", names, tuple(reg.theta))
    keep = list(base.pivots)

    def labels(symbol, cols):
        return tuple(f"d{symbol}{r + 1}/d{c}" for r in range(n) for c in cols)

    def regressor_pair(y_p, y_h, cols, suffix=""):
        return [
            _mat(
                f"Yp{suffix}",
                "momentum regressor, M dq = Yp theta (units of p per unit of theta)",
                y_p,
                labels("p", cols),
            ),
            _mat(
                f"Yh{suffix}",
                "C^T dq - g - tau_friction = Yh theta (units of tau per unit of theta)",
                y_h,
                labels("h", cols),
            ),
        ]

    torque_doc = regressor.TORQUE_MODEL
    add(
        "torque_regressor",
        f"Joint-torque regressor: {torque_doc} (theta: docs/identification.md).",
        [q, dq, ddq],
        [_mat("Y", "torque regressor (units of tau per unit of theta)", reg.torque, labels("tau", names))],
    )
    add(
        "momentum_regressor",
        "Momentum regressors (ddq-free): M dq = Yp theta and C^T dq - g - tau_friction = Yh theta, "
        "so tau = d/dt (Yp theta) - Yh theta (the observer's form).",
        [q, dq],
        regressor_pair(reg.momentum, reg.momentum_rate, names),
    )
    base_cols = [base.names[b] for b in range(base.count)]
    add(
        "base_torque_regressor",
        f"The base-parameter columns of the torque regressor: Y theta = Yb theta_b ({base.count} base parameters).",
        [q, dq, ddq],
        [_mat("Yb", "base torque regressor", reg.torque[:, keep], labels("tau", base_cols))],
    )
    add(
        "base_momentum_regressor",
        "The base-parameter columns of the momentum regressors: Yp theta = Ypb theta_b, Yh theta = Yhb theta_b.",
        [q, dq],
        regressor_pair(reg.momentum[:, keep], reg.momentum_rate[:, keep], base_cols, "b"),
    )
    theta_b = base.k * reg.theta
    add(
        "base_parameters",
        "Base parameters theta_b = K theta, the identifiable combinations (K exact in the geometry).",
        [theta],
        [_vec("theta_b", "base parameters", theta_b.applyfunc(sp.expand), tuple(base_cols))],
    )


def check_controller_tasks(module: ModuleSpec) -> None:
    """A controller's task part names a function whose inputs are among the controller's."""
    by_name = {fn.name: fn for fn in module.functions}
    for fn in module.functions:
        if fn.task is None:
            continue
        task, zero = fn.task
        own = {a.name for a in fn.inputs}
        if not fn.controller or task not in by_name:
            raise ValueError(
                f"spec: {fn.name}: task {task!r} is not a function of the spec (or {fn.name} is no controller)"
            )
        missing = ({a.name for a in by_name[task].inputs} | set(zero)) - own
        if missing:
            raise ValueError(
                f"spec: {fn.name}: task {task} needs {', '.join(sorted(missing))}, not inputs of {fn.name}"
            )


def check_inputs_cover_outputs(module: ModuleSpec) -> None:
    """Every symbol an output uses must be an input or a robot parameter."""
    params = {f.symbol for f in module.params}
    for fn in module.functions:
        known = params | {sym for arg in fn.inputs for sym in arg.values}
        for sym, expr in fn.definitions:
            missing = symbols_in([expr]) - known
            if missing:
                names = ", ".join(sorted(str(m) for m in missing))
                raise ValueError(
                    f"spec: {fn.name}: intermediate {sym} uses {names}, defined neither before nor as input"
                )
            known.add(sym)
        for arg in fn.outputs:
            missing = symbols_in(arg.values) - known
            if missing:
                names = ", ".join(sorted(str(m) for m in missing))
                raise ValueError(f"spec: {fn.name}: output {arg.name} uses {names}, which is not an input")
