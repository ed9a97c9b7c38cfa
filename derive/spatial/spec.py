"""The functions emitted for a spatial chain: the same ModuleSpec every target prints.

Each function carries the part of the chain's program (derive/spatial/program.py)
its outputs read, in program order; the lowering CSEs it with the outputs. The
params struct holds each body's inertial parameters (mass, centre of mass, inertia
about it, as URDF gives them) and g0; the kinematic geometry (joint origins, axes,
the tool frame) is folded in as exact constants in both builds.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from ..codegen.spec import (
    EPS_AVOIDANCE_DEFAULT,
    EPS_GRADIENT_DEFAULT,
    LAM_DEFAULT,
    Arg,
    FunctionSpec,
    ModuleSpec,
    ParamField,
    Regulariser,
    check_controller_tasks,
    check_inputs_cover_outputs,
    display_path,
)
from .chain import PRISMATIC, Chain
from .model import SpatialModel

INERTIA_AXES = ("xx", "xy", "xz", "yy", "yz", "zz")
PARAM_GROUPS = (
    ("mass", "body masses m_i (kg)"),
    ("com_x", "centre of mass x in body i's frame (m)"),
    ("com_y", "centre of mass y in body i's frame (m)"),
    ("com_z", "centre of mass z in body i's frame (m)"),
) + tuple((f"inertia_{a}", f"inertia I{a} about the centre of mass, body i's axes (kg m^2)") for a in INERTIA_AXES)


def _flat(m) -> tuple[sp.Expr, ...]:
    return tuple(m[i, j] for i in range(m.rows) for j in range(m.cols))


def _labels(prefix: str, rows: int, cols: int) -> tuple[str, ...]:
    return tuple(f"{prefix}({i + 1},{j + 1})" for i in range(rows) for j in range(cols))


def _vec(name, doc, values, labels=None) -> Arg:
    values = tuple(values)
    return Arg(name, (len(values),), doc, labels or tuple(f"{name}{i + 1}" for i in range(len(values))), values)


def _mat(name, doc, m: sp.Matrix, labels=None) -> Arg:
    return Arg(name, (m.rows, m.cols), doc, labels or _labels(name, m.rows, m.cols), _flat(m))


def _joint_units(chain: Chain):
    """(position unit, rate unit, generalised-force unit) per joint."""
    return [("m", "m/s", "N") if j.kind == PRISMATIC else ("rad", "rad/s", "N m") for j in chain.joints]


def build_spatial_spec(model: SpatialModel) -> ModuleSpec:
    chain, e, n = model.chain, model.expr, model.n
    units = _joint_units(chain)
    mixed = len({u for u in units}) > 1
    pos_u = "rad or m" if mixed else units[0][0]
    rate_u = "rad/s or m/s" if mixed else units[0][1]
    force_u = "N m or N" if mixed else units[0][2]
    joint_names = tuple(j.name for j in chain.joints)

    q = _vec("q", f"joint positions ({pos_u}), joints {', '.join(joint_names)}", model.q)
    dq = _vec("dq", f"joint velocities ({rate_u})", model.dq)
    ddq = _vec("ddq", f"joint accelerations ({rate_u}/s)", model.ddq)
    tau_in = _vec("tau", f"applied joint forces/torques ({force_u})", model.tau)
    frame = f"tool frame of link {chain.tip}"
    twist_rows = ("vx", "vy", "vz", "wx", "wy", "wz")
    j_labels = tuple(f"d{r}/dq{c + 1}" for r in twist_rows for c in range(n))

    position = _vec("position", f"{frame}: origin in the base frame (m)", e["position"], ("x", "y", "z"))
    rotation = _mat("R", f"{frame}: rotation in the base frame (row-major; columns are its axes)", e["rotation"])
    jac = _mat(
        "J",
        "geometric Jacobian, rows [v; omega] of the tool point, in the base frame (m/rad, unitless)",
        e["jacobian"],
        j_labels,
    )
    jac_tool = _mat(
        "J", "geometric Jacobian, rows [v; omega] of the tool point, in the tool frame", e["jacobian_tool"], j_labels
    )
    mass = _mat("M", "joint-space inertia matrix (kg m^2, kg for prismatic rows)", e["mass_matrix"])
    c_dq = _vec("c", f"C(q, dq) dq ({force_u})", e["coriolis_torque"])
    g = _vec("g", f"gravity torque ({force_u})", e["gravity_torque"])

    f: list[FunctionSpec] = []

    def add(name, doc, inputs, outputs, regs=(), uses_state=False, controller=False, task=None):
        f.append(
            FunctionSpec(
                name, doc, tuple(inputs), tuple(outputs), tuple(regs), uses_state, controller, task, trig="joint"
            )
        )

    add("fk", "Tool pose: position and rotation matrix in the base frame.", [q], [position, rotation])
    quaternion = _vec(
        "quat",
        f"{frame}: orientation as a unit quaternion (w, x, y, z), Hamilton, w >= 0",
        e["quaternion"],
        ("w", "x", "y", "z"),
    )
    add(
        "fk_quaternion",
        "Tool pose: position and orientation quaternion (w, x, y, z) in the base frame (Shepperd's method).",
        [q],
        [position, quaternion],
    )
    add("jacobian", "Geometric Jacobian of the tool point in the base frame, rows [v; omega].", [q], [jac])
    add("jacobian_tool", "Geometric Jacobian in the tool frame: blockdiag(R^T, R^T) J.", [q], [jac_tool])
    add("fk_jacobian", "Tool pose and base-frame Jacobian in one call.", [q], [position, rotation, jac])
    add(
        "jacobian_dot",
        "Time derivative of the base-frame Jacobian along dq.",
        [q, dq],
        [_mat("Jdot", "d/dt J (per s)", e["jacobian_dot"], tuple("d/dt " + x for x in j_labels))],
    )
    add(
        "jacobian_dot_times_dq",
        "Jdot dq: the tool point's classical acceleration [a; alpha] at ddq = 0, base frame.",
        [q, dq],
        [_vec("Jdot_dq", "J dot dq (m/s^2, rad/s^2)", e["jacobian_dot_times_dq"], twist_rows)],
    )
    twist = sp.Matrix([sum((e["jacobian"][r, c] * model.dq[c] for c in range(n)), sp.Integer(0)) for r in range(6)])
    add(
        "tcp_velocity",
        "Tool twist J dq = [v; omega] in the base frame.",
        [q, dq],
        [_vec("velocity", "tool twist (m/s, rad/s)", twist, twist_rows)],
    )
    add("mass_matrix", "Joint-space inertia matrix M(q) by the composite-rigid-body algorithm.", [q], [mass])
    add(
        "coriolis_matrix",
        "Coriolis matrix C(q, dq) of the Christoffel symbols of M; M dot - 2 C is skew.",
        [q, dq],
        [_mat("C", "Coriolis matrix", e["coriolis_matrix"])],
    )
    add("coriolis_torque", "C(q, dq) dq by the recursive Newton-Euler algorithm.", [q, dq], [c_dq])
    add("gravity_torque", "Gravity torque g(q) (gravity along -z of the base frame).", [q], [g])
    add("mass_coriolis_gravity", "M(q), C(q, dq) dq and g(q) in one call.", [q, dq], [mass, c_dq, g])
    add(
        "model_terms",
        "Tool pose, base-frame Jacobian, M(q), C(q, dq) dq and g(q) in one call (one sin/cos per joint).",
        [q, dq],
        [position, rotation, jac, mass, c_dq, g],
    )
    add(
        "momentum",
        "Generalised momentum M(q) dq.",
        [q, dq],
        [_vec("momentum", "generalised momentum", e["momentum"])],
    )
    add(
        "inverse_dynamics",
        "tau = M(q) ddq + C(q, dq) dq + g(q) by the recursive Newton-Euler algorithm (no friction).",
        [q, dq, ddq],
        [_vec("tau", f"joint forces/torques ({force_u})", e["inverse_dynamics"])],
    )
    add(
        "forward_dynamics",
        "ddq = M^-1 (tau - C dq - g) by an unrolled LDL^T of M (no friction).",
        [q, dq, tau_in],
        [_vec("ddq", f"joint accelerations ({rate_u}/s)", e["forward_dynamics"])],
    )

    _add_control(add, model, q, dq, tau_in, force_u)

    program = model.program
    order = {sym: k for k, (sym, _) in enumerate(program.definitions)}
    functions = []
    for fn in f:
        roots = [x for out in fn.outputs for x in out.values]
        needed = program._needed(roots)
        defs = tuple(sorted(((s, program.definition(s)) for s in needed), key=lambda d: order[d[0]]))
        functions.append(replace(fn, definitions=defs))

    p = model.params
    values = p.values(chain)
    fields: list[ParamField] = []
    groups = (
        [p.mass] + [tuple(c[k] for c in p.com) for k in range(3)] + [tuple(i[k] for i in p.inertia) for k in range(6)]
    )
    for (group, _), syms in zip(PARAM_GROUPS, groups):
        fields.extend(ParamField(sym, group, i, values[sym]) for i, sym in enumerate(syms))
    fields.append(ParamField(p.gravity, "gravity", None, values[p.gravity]))
    module = ModuleSpec(
        robot=chain.name,
        source=display_path(chain.source),
        n=n,
        params=tuple(fields),
        functions=tuple(functions),
        dq=tuple(model.dq),
        param_groups=PARAM_GROUPS,
        gravity_axis="-z",
        program=tuple(program.definitions),
    )
    check_inputs_cover_outputs(module)
    check_controller_tasks(module)
    return module


ORIENTATION_ERROR = "e_o = 1/2 vee(R R_d^T - R_d R^T) = sin(theta) u for the rotation (theta, u) from R_d to R"


def _add_control(add, model: SpatialModel, q: Arg, dq: Arg, tau_in: Arg, force_u: str) -> None:
    """Manipulability, pseudo-inverse, projectors, the control laws and the observer (control.py)."""
    e, k, n = model.expr, model.gains, model.n
    assert k is not None
    sc = lambda name, doc, sym: Arg(name, (), doc, (name,), (sym,))  # noqa: E731
    q_d = _vec("q_d", "joint target", k.q_d)
    k_p = _mat("K_p", "joint stiffness", k.k_p)
    k_d = _mat("K_d", "joint damping", k.k_d)
    x_d = _vec("x_d", "tool position target in the base frame (m)", k.x_d, ("x_d", "y_d", "z_d"))
    r_d = _mat("R_d", "tool orientation target in the base frame (row-major rotation matrix)", k.r_d)
    k_t = _mat("K", "task stiffness, rows/cols [position (N/m); orientation (N m/rad)]", k.k_t)
    d_t = _mat("D", "task damping, rows/cols [v (N s/m); omega (N m s/rad)]", k.d_t)
    d_null = _mat("D_null", "nullspace joint damping", k.d_null)
    k_s = sc("k_s", "singularity-avoidance gain (U = k_s / (2 (m^2 + eps)))", k.k_s)
    m_thr = sc("m_threshold", "manipulability below which avoidance acts", k.m_threshold)
    eps_grad = sc("eps", "smoothing of sqrt(m^2 + eps^2)", k.eps)
    eps_avoid = sc("eps", "regulariser added to m^2", k.eps)
    lam = sc("lam", "damping of the 6 x 6 Gram matrix inverses", k.lam)
    friction = _vec("b", "joint viscous friction the law compensates, tau_f = -b_i dq_i", k.b)
    k_i = _mat("K_I", "observer gain (1/s)", k.k_i)
    dt = sc("dt", "observer step (s)", k.dt)
    labels = tuple(f"sigma{i + 1}" for i in range(n))
    sigma_in = Arg("sigma", (n,), "observer integral state p(0) + int(...)", labels, tuple(k.sigma), in_state=True)
    hat_labels = tuple(f"tau_hat{i + 1}" for i in range(n))
    tau_hat_in = Arg("tau_hat", (n,), "external torque estimate", hat_labels, tuple(k.tau_hat), in_state=True)
    lam_static = Regulariser(
        "lam",
        LAM_DEFAULT,
        "inverts J J^T + lam^2 I (positive definite for lam > 0); exact for lam = 0 off singularities",
    )
    lam_dynamic = Regulariser(
        "lam",
        LAM_DEFAULT,
        "inverts J M^-1 J^T + lam^2 I (positive definite for lam > 0); exact for lam = 0 off singularities",
    )
    eps_grad_reg = Regulariser("eps", EPS_GRADIENT_DEFAULT, "differentiates sqrt(m^2 + eps^2); finite for eps > 0")
    eps_avoid_reg = Regulariser("eps", EPS_AVOIDANCE_DEFAULT, "divides by (m^2 + eps)^2, finite for eps > 0")
    tau_doc = f"joint force/torque command ({force_u})"

    def tau_out(values):
        return _vec("tau", tau_doc, values)

    add(
        "manipulability",
        "Manipulability sqrt(det(J J^T)) of the 6 x n Jacobian (Cauchy-Binet: exact, 0 at singularities).",
        [q],
        [Arg("m", (), "manipulability", ("m",), tuple(e["manipulability"]))],
    )
    add(
        "manipulability_translational",
        "Manipulability sqrt(det(Jv Jv^T)) of the 3 x n translational rows (m^3 for revolute joints).",
        [q],
        [Arg("m", (), "translational manipulability", ("m",), tuple(e["manipulability_translational"]))],
    )
    add(
        "manipulability_gradient",
        "Gradient d/dq sqrt(m^2 + eps^2) of the 6 x n manipulability.",
        [q, eps_grad],
        [_vec("grad", "gradient", e["manipulability_gradient"])],
        [eps_grad_reg],
    )
    add(
        "pseudo_inverse",
        "Damped pseudo-inverse J^T (J J^T + lam^2 I)^-1 of the 6 x n Jacobian (n x 6).",
        [q, lam],
        [_mat("Jpinv", "pseudo-inverse, n x 6", e["pseudo_inverse"])],
        [lam_static],
    )
    add(
        "nullspace_projector",
        "Dynamically consistent projector I - J^T Lambda J M^-1, Lambda = (J M^-1 J^T + lam^2 I)^-1.",
        [q, lam],
        [_mat("N", "projector (unitless)", e["nullspace_projector"])],
        [lam_dynamic],
    )
    add(
        "nullspace_projector_static",
        "Static projector I - J^+ J with the damped pseudo-inverse.",
        [q, lam],
        [_mat("N", "projector (unitless)", e["nullspace_projector_static"])],
        [lam_static],
    )
    add(
        "pose_error",
        f"Task error [p - x_d; e_o], {ORIENTATION_ERROR}.",
        [q, x_d, r_d],
        [_vec("e", "pose error (m, rad)", e["pose_error"], ("ex", "ey", "ez", "eox", "eoy", "eoz"))],
    )
    add("gravity_compensation", "tau = g(q).", [q], [tau_out(e["gravity_compensation"])], controller=True)
    add(
        "joint_pd",
        "tau = -K_p (q - q_d) - K_d dq + g(q).",
        [q, dq, q_d, k_p, k_d],
        [tau_out(e["joint_pd"])],
        controller=True,
    )
    add(
        "cartesian_impedance",
        f"tau = J^T (-K e - D J dq) + g(q) on the pose, e = [p - x_d; e_o], {ORIENTATION_ERROR}.",
        [q, dq, x_d, r_d, k_t, d_t],
        [tau_out(e["cartesian_impedance"])],
        controller=True,
    )
    add(
        "nullspace_damping",
        "tau = -N D_null dq with the dynamically consistent projector.",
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
        "tau = -dU/dq, U = k_s / (2 (m^2 + eps)) while m < m_threshold (6 x n manipulability).",
        [q, k_s, m_thr, eps_avoid],
        [tau_out(e["singularity_avoidance"])],
        [eps_avoid_reg],
    )
    add(
        "complete_control",
        "Pose impedance + g + N (-D_null dq) + N tau_avoid with the dynamically consistent projector.",
        [q, dq, x_d, r_d, k_t, d_t, d_null, k_s, m_thr, eps_avoid, lam],
        [tau_out(e["complete_control"])],
        [eps_avoid_reg, lam_dynamic],
        controller=True,
        task=("cartesian_impedance", ()),
    )
    add(
        "operational_space_control",
        "Operational-space law on the pose: J^T Lambda (-K e - D J dq - Jdot dq + J M^-1 (C dq + b dq)) + g "
        "- N D_null dq, Lambda = (J M^-1 J^T + lam^2 I)^-1; for lam = 0 the task coordinates follow "
        "d/dt (J dq) = -K e - D J dq whatever the nullspace does.",
        [q, dq, x_d, r_d, k_t, d_t, friction, d_null, lam],
        [tau_out(e["operational_space_control"])],
        [lam_dynamic],
        controller=True,
        task=("operational_space_control", ("D_null",)),
    )
    add(
        "joint_pd_nullspace_damping",
        "tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq with the dynamically consistent projector.",
        [q, dq, q_d, k_p, k_d, d_null, lam],
        [tau_out(e["joint_pd_nullspace_damping"])],
        [lam_dynamic],
        controller=True,
        task=("joint_pd", ()),
    )
    sigma_out = Arg("sigma", (n,), sigma_in.doc, labels, tuple(e["momentum"]), in_state=True)
    zero_out = Arg("tau_hat", (n,), tau_hat_in.doc, hat_labels, (sp.Integer(0),) * n, in_state=True)
    add(
        "observer_init",
        "Start the momentum observer: sigma = p(q, dq), tau_hat = 0.",
        [q, dq],
        [sigma_out, zero_out],
        uses_state=True,
    )
    add(
        "observer_step",
        "One explicit-Euler step: sigma += dt (tau + C^T dq - g + tau_hat); tau_hat = K_I (p - sigma).",
        [q, dq, tau_in, k_i, dt, sigma_in, tau_hat_in],
        [
            Arg("sigma", (n,), sigma_in.doc, labels, tuple(e["observer_step_sigma"]), in_state=True),
            Arg("tau_hat", (n,), tau_hat_in.doc, hat_labels, tuple(e["observer_step_tau_hat"]), in_state=True),
        ],
        uses_state=True,
    )
