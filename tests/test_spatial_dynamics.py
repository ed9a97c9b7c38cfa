"""The proof of the spatial chains (issue 14, "Proof"): every generated function of a URDF arm against
Pinocchio and against the physics it must obey, on the numpy target and on the generated C.

Arms (tests/spatial_helpers.py): the Franka Panda (7 joints, fingers locked), the UR5 (6), the Unitree
z1 (6, gripper joint locked) from example-robot-data, and tests/data/urdf/mixed4.urdf (a prismatic joint
with a negative axis, a continuous joint, unaligned axes, fixed links merged on and off the chain, one
revolute joint locked). Each is generated once per session (derive.codegen.generate, every target) and
its C built with the project's strict flags; N_STATES = 120 seeded states per arm (q within the joint
limits, +-pi where none; dq, ddq, tau ~ U(-2, 2)).

1. Pinocchio, from the same URDF (locked joints by buildReducedModel, gravity (0, 0, -9.81)): M, C, C dq,
   g, RNEA, ABA, the frame pose, the frame Jacobian (LOCAL_WORLD_ALIGNED and LOCAL), J dot and J dot dq,
   to 1e-10 scaled by the magnitude, for numpy and the double C build with and without <NAME>_FOLD_PARAMS.
2. Physics identities on the numpy target: M SPD, Mdot - 2C skew, C dq, the Christoffel symbols of M by
   finite differences, J = dFK/dq, J dot = dJ/dt, forward dynamics inverts inverse dynamics, momentum,
   conservation of energy in free fall (RK4).
3. Parameters: g = 0 gives no gravity torque; M, C, g are linear in the inertial parameters.
"""

from __future__ import annotations

import ctypes
import ctypes.util

import numpy as np
import pytest
import spatial_helpers as sh

ARMS = sh.ARMS
PINOCCHIO_TOL = 1e-10  # normwise per state, relative to max(1, |reference|_inf)
TARGETS = ("numpy", "c_double", "c_double_folded")
FD_STEP = 1e-5  # central differences: truncation ~ h^2 |f'''| ~ 1e-10, rounding ~ u |f| / h ~ 1e-11
FD_TOL = 1e-7  # per state, relative to max(1, |quantity|_inf): 1000 x the finite-difference error


@pytest.fixture(scope="session", params=ARMS)
def key(request) -> str:
    """The arm (session-scoped, so pytest runs each arm's tests together while the next one generates)."""
    return request.param


@pytest.fixture
def arm(spatial_bank, key) -> sh.Arm:
    return spatial_bank.arm(key)


@pytest.fixture
def reference(arm):
    pytest.importorskip("pinocchio")
    return arm.reference


assert_close = sh.assert_close


def _states(arm, *names):
    return {k: arm.states[k] for k in names}


# ------------------------------------------------------------------ 1. Pinocchio

# quantity: (Pinocchio's route, what a failure means)
PINOCCHIO_ROUTES = {
    "position": ("oMf[tip].translation", "the tool frame's origin (joint origins, axes or the tool offset)"),
    "R": ("oMf[tip].rotation", "the tool frame's orientation"),
    "quat": ("Quaternion(oMf[tip].rotation), w >= 0", "the tool orientation's quaternion (Shepperd's branches)"),
    "J": ("getFrameJacobian LOCAL_WORLD_ALIGNED", "the base-frame Jacobian [v; omega] of the tool point"),
    "J_tool": ("getFrameJacobian LOCAL", "the tool-frame Jacobian blockdiag(R^T, R^T) J"),
    "Jdot": ("getFrameJacobianTimeVariation LOCAL_WORLD_ALIGNED", "d/dt of the base-frame Jacobian along dq"),
    "Jdot_dq": ("getFrameClassicalAcceleration LOCAL_WORLD_ALIGNED at ddq = 0", "the classical J dot dq"),
    "M": ("crba, upper triangle symmetrised", "the mass matrix (CRBA, inertia transforms)"),
    "C": ("computeCoriolisMatrix", "the Coriolis matrix (Christoffel symbols of M)"),
    "c": ("nonLinearEffects - computeGeneralizedGravity", "C(q, dq) dq (RNEA without gravity)"),
    "g": ("computeGeneralizedGravity", "the gravity torque"),
    "tau": ("rnea", "inverse dynamics"),
    "ddq": ("aba", "forward dynamics (LDL^T of M)"),
    "momentum": ("crba(q) dq", "the generalised momentum M dq"),
}


@pytest.mark.parametrize("quantity", tuple(PINOCCHIO_ROUTES))
@pytest.mark.parametrize("target", TARGETS)
def test_agrees_with_pinocchio(arm, reference, target, quantity):
    """Fact 1: at N_STATES seeded states, the target's quantity equals Pinocchio's from the same URDF to
    1e-10 x max(1, |value|). A failure names the quantity (PINOCCHIO_ROUTES: Pinocchio's function and what
    differs: geometry, inertia transforms, a Coriolis term, the solve), the worst state and entry."""
    route, meaning = PINOCCHIO_ROUTES[quantity]
    got = arm.ours(target, quantity)
    assert_close(
        f"{arm.key} {target} {quantity} ({meaning}) against Pinocchio's {route}",
        got,
        reference[quantity],
        PINOCCHIO_TOL,
        _states(arm, "q", "dq", "ddq", "tau"),
    )


def test_pinocchio_jacobian_time_variation_is_the_derivative_of_the_jacobian(arm, reference):
    """Fact 1 (what Pinocchio's getFrameJacobianTimeVariation in LOCAL_WORLD_ALIGNED returns): the central
    difference of Pinocchio's own LOCAL_WORLD_ALIGNED frame Jacobian along dq. So comparing our jacobian_dot
    with it compares d/dt J with d/dt J; a failure means Pinocchio's convention is not the one assumed."""
    p = arm.pinocchio
    s, h = arm.states, 1e-6
    lwa = p.pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def jacobian(q):
        p.pin.computeJointJacobians(p.model, p.data, p.configuration(q))
        p.pin.updateFramePlacements(p.model, p.data)
        return p.pin.getFrameJacobian(p.model, p.data, p.frame, lwa).copy()

    fd = np.array([(jacobian(q + h * v) - jacobian(q - h * v)) / (2 * h) for q, v in zip(s["q"], s["dq"])])
    assert_close(f"{arm.key}: Pinocchio's LWA J dot against d/dt of its LWA J", reference["Jdot"], fd, 1e-6)


def test_quaternion_comparison_reaches_every_branch(arm, reference):
    """The seeded states put the tool orientation in each of Shepperd's four branches (trace > 0, else the
    largest diagonal entry of R) at least 5 times, so the quaternion against Pinocchio above checks every
    branch; and the quaternion's rotation matrix is fk's R to 1e-14. A failure names the branch missing."""
    rot = reference["R"]
    diag = np.diagonal(rot, axis1=1, axis2=2)
    branch = np.where(np.trace(rot, axis1=1, axis2=2) > 0, 3, np.argmax(diag, axis=1))
    counts = np.bincount(branch, minlength=4)
    assert counts.min() >= 5, f"{arm.key}: branch counts (x, y, z, w) {counts.tolist()}"
    w, x, y, z = np.moveaxis(arm.numpy.fk_quaternion(arm.states["q"])[1], -1, 0)
    from_quat = np.stack(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    ).transpose(2, 0, 1)
    assert_close(f"{arm.key}: R of the quaternion against fk's R", from_quat, arm.numpy.fk(arm.states["q"])[1], 1e-14)


FLOAT_TOL = 1e-4  # per state, relative to max(1, |value|); float's unit roundoff is 6e-8
FLOAT_QUANTITIES = tuple(q for q in sh.QUANTITIES if q != "ddq")


@pytest.mark.parametrize("quantity", FLOAT_QUANTITIES)
@pytest.mark.parametrize("target", ("c_float", "c_float_folded"))
def test_float_build_agrees_with_numpy(arm, target, quantity):
    """The float builds (params and folded) return the numpy target's values at the same (float-rounded)
    inputs to FLOAT_TOL x max(1, |value|): single precision loses no more than a few hundred roundings.
    (Forward dynamics is left out: cond(M) of these arms, up to ~1e4, amplifies float rounding in the
    solve.) A failure names the quantity, state and entry."""
    function, index, inputs = sh.QUANTITIES[quantity]
    rounded = [arm.states[k].astype(np.float32).astype(np.float64) for k in inputs]
    got = getattr(arm.target(target), function)(*rounded)
    expected = getattr(arm.numpy, function)(*rounded)
    if index is not None:
        got, expected = got[index], expected[index]
    assert_close(f"{arm.key} {target} {quantity} against numpy", got, expected, FLOAT_TOL, _states(arm, *inputs))


@pytest.mark.parametrize("build", tuple(sh.BUILDS))
def test_c_builds_warning_free(arm, build):
    """The generated C compiles with -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion
    -Wshadow -Werror (codegen_helpers.STRICT; -O2 in double, -O0 in float: spatial_helpers.OPT says why)
    in double and float, with parameters from the struct and
    folded (-D<NAME>_FOLD_PARAMS). A failure shows the compiler's message."""
    b = arm.build(build)
    assert b["ok"], f"{arm.key}: {build} does not build cleanly:\n{b['log']}"


@pytest.mark.parametrize("target", TARGETS)
def test_combined_functions_agree_with_the_single_ones(arm, target):
    """fk_jacobian, mass_coriolis_gravity, model_terms and tcp_velocity return what fk, jacobian,
    mass_matrix, coriolis_torque and gravity_torque do (J dq for the twist), to rounding. A failure names
    the combined function and output that differs."""
    t, s = arm.target(target), arm.states
    q, dq = s["q"], s["dq"]
    pos, rot = t.fk(q)
    jac, mass, c, g = t.jacobian(q), t.mass_matrix(q), t.coriolis_torque(q, dq), t.gravity_torque(q)
    checks = {
        "fk_jacobian": (t.fk_jacobian(q), (pos, rot, jac)),
        "mass_coriolis_gravity": (t.mass_coriolis_gravity(q, dq), (mass, c, g)),
        "model_terms": (t.model_terms(q, dq), (pos, rot, jac, mass, c, g)),
        "tcp_velocity": ((t.tcp_velocity(q, dq),), (np.einsum("bij,bj->bi", jac, dq),)),
    }
    for name, (got, expected) in checks.items():
        for k, (a, b) in enumerate(zip(got, expected)):
            assert_close(f"{arm.key} {target} {name} output {k}", a, b, 1e-13, _states(arm, "q", "dq"))


SC_STATES = 12
# The two bodies print the same terms under different names (sin_q1 for _tmp3), and a sum's terms are
# printed in name order: the summation order, so the rounding, can differ. Most functions agree to 1e-15;
# complete_control near a singularity (m^2 ~ eps: k_s / (m^2 + eps)^2 times a cancelling d(m^2)/dq) to 1e-13,
# and mixed4's operational_space_control (a 6-row task on 4 joints: J M^-1 J^T is singular and
# Lambda ~ 1/lam^2) to 1.03e-12 at its state 1. A sine read for a cosine differs by O(1).
SC_TOL = 3e-12


def _example_input(arg: dict, rng) -> np.ndarray:
    """A value for one input of a generated function, by name and shape: a rotation for R_d, a symmetric
    positive definite matrix for a square gain, the regularisers' defaults, normal draws otherwise."""
    shape = tuple(arg["shape"])
    # lam = 0.1: on an arm with fewer than 6 joints (mixed4) J M^-1 J^T is singular, and lam = 1e-3 would
    # make Lambda ~1e6 amplify the last-bit differences of SC_TOL's summation order to 1e-8
    scalars = {"lam": 0.1, "eps": 1e-6, "k_s": 0.01, "m_threshold": 0.05, "dt": 1e-3}
    if arg["name"] in scalars:
        return np.asarray(scalars[arg["name"]])
    if arg["name"] == "R_d":
        q, r = np.linalg.qr(rng.normal(size=(3, 3)))
        q = q * np.sign(np.diag(r))
        return q * np.sign(np.linalg.det(q))
    if len(shape) == 2 and shape[0] == shape[1]:
        a = rng.normal(size=shape)
        return a @ a.T + shape[0] * np.eye(shape[0])
    return rng.normal(size=shape)


@pytest.mark.parametrize("target", ("c_double", "c_double_folded"))
def test_sincos_entries_equal_the_plain_ones(arm, target):
    """Every stateless function with an _sc entry (sin q, cos q given by the caller: the model terms,
    inverse dynamics, the controllers) returns what the plain entry returns from q, to SC_TOL relative,
    at SC_STATES seeded states with libm's sin and cos passed in (the C library's own, which the plain
    entry calls: numpy's may differ in the last bit, which the avoidance term near a singularity
    amplifies): the two share one lowering, so a difference means the sine/cosine substitution broke (a
    joint's sin read as another's, a cos for a sin).
    """
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    libm.sin.restype = libm.cos.restype = ctypes.c_double
    libm.sin.argtypes = libm.cos.argtypes = (ctypes.c_double,)
    c = arm.target(target)
    ffi, lib, name = c.ffi, c.lib, c.name
    rng = np.random.default_rng(sh.seed_of(arm.key) + 11)
    functions = [f for f in c.manifest["functions"] if f.get("sincos") and not f["uses_state"]]
    assert {"inverse_dynamics", "forward_dynamics", "model_terms", "operational_space_control"} <= {
        f["name"] for f in functions
    }
    params = ffi.NULL if c.fold else c._params
    for f in functions:
        for i in range(SC_STATES):
            values = [_example_input(a, rng) for a in f["inputs"]]
            values[0] = arm.states["q"][i]
            buffers = [ffi.new(f"{name}_real[]", [float(x) for x in np.ravel(v)]) for v in values]
            args = [b if a["shape"] else float(v) for a, b, v in zip(f["inputs"], buffers, values)]
            plain = [ffi.new(f"{name}_real[]", a["size"]) for a in f["outputs"]]
            twin = [ffi.new(f"{name}_real[]", a["size"]) for a in f["outputs"]]
            getattr(lib, f["c_name"])(*args, params, *plain)
            sin_q = ffi.new(f"{name}_real[]", [libm.sin(x) for x in values[0]])
            cos_q = ffi.new(f"{name}_real[]", [libm.cos(x) for x in values[0]])
            getattr(lib, f["sincos"])(sin_q, cos_q, *args, params, *twin)
            for a, x, y in zip(f["outputs"], plain, twin):
                want, got = np.frombuffer(ffi.buffer(x), np.float64), np.frombuffer(ffi.buffer(y), np.float64)
                scale = max(1.0, float(np.abs(want).max()))
                err = float(np.abs(got - want).max()) / scale
                assert err <= SC_TOL, (
                    f"{arm.key} {target}: {f['sincos']} output {a['name']} differs by {err:.3g} at state {i}"
                )


# ------------------------------------------------------------------ 2. physics identities (numpy)


def test_mass_matrix_is_symmetric_positive_definite(arm):
    """M(q) = M(q)^T exactly (each off-diagonal pair is one generated value) and every eigenvalue > 0,
    at every state. A failure names the state and the asymmetry or the smallest eigenvalue."""
    m = arm.numpy.mass_matrix(arm.states["q"])
    asym = np.abs(m - np.swapaxes(m, 1, 2)).max(axis=(1, 2))
    assert asym.max() == 0.0, f"{arm.key}: M - M^T reaches {asym.max():.3g} at state {int(np.argmax(asym))}"
    low = np.linalg.eigvalsh(m)[:, 0]
    i = int(np.argmin(low))
    assert low[i] > 0, f"{arm.key}: M is not positive definite at state {i}: smallest eigenvalue {low[i]!r}"


def _mdot(arm, q, dq, h=FD_STEP):
    """d/dt M along dq by a central difference."""
    f = arm.numpy.mass_matrix
    return (f(q + h * dq) - f(q - h * dq)) / (2 * h)


def test_mdot_minus_2c_is_skew(arm):
    """N = Mdot - 2 C(q, dq) is skew-symmetric (N + N^T = 0; Mdot by a central difference of M along dq,
    h = 1e-5: error ~1e-10). A failure means C is not the Christoffel-consistent matrix of M (a Coriolis
    term dropped or mis-scaled); note that a transposed C still passes here: the Christoffel test and
    Pinocchio's C catch that."""
    q, dq = arm.states["q"], arm.states["dq"]
    mdot = _mdot(arm, q, dq)
    n = mdot - 2 * arm.numpy.coriolis_matrix(q, dq)
    assert_close(
        f"{arm.key}: (Mdot - 2C) + (Mdot - 2C)^T",
        n + np.swapaxes(n, 1, 2),
        0 * n,
        FD_TOL,
        _states(arm, "q", "dq"),
        mdot,
    )


def test_coriolis_matrix_times_dq_is_coriolis_torque(arm):
    """coriolis_matrix(q, dq) dq equals coriolis_torque(q, dq) (the RNEA's C dq, an independent route):
    a failure means the two disagree on a velocity-product term (or C is transposed)."""
    q, dq = arm.states["q"], arm.states["dq"]
    c_mat = arm.numpy.coriolis_matrix(q, dq)
    assert_close(
        f"{arm.key}: C(q, dq) dq against coriolis_torque",
        np.einsum("bij,bj->bi", c_mat, dq),
        arm.numpy.coriolis_torque(q, dq),
        1e-12,
        _states(arm, "q", "dq"),
    )


def test_coriolis_matrix_is_the_christoffel_matrix_of_m(arm):
    """C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i with every partial of M by a central
    difference (h = 1e-5): C is built from the generated mass matrix alone, so this checks the generated
    Coriolis matrix against M itself, entry by entry. A failure names the entry (k, j) that differs (a
    transposed C or a wrong Christoffel index fails here even where C dq is right)."""
    q, dq = arm.states["q"], arm.states["dq"]
    n, h, f = arm.n, FD_STEP, arm.numpy.mass_matrix
    eye = np.eye(n)
    # dm[b, i, k, j] = dM_kj / dq_i at state b
    dm = np.stack([(f(q + h * eye[i]) - f(q - h * eye[i])) / (2 * h) for i in range(n)], axis=1)
    christoffel = 0.5 * (
        np.einsum("bikj,bi->bkj", dm, dq) + np.einsum("bjki,bi->bkj", dm, dq) - np.einsum("bkij,bi->bkj", dm, dq)
    )
    c_mat = arm.numpy.coriolis_matrix(q, dq)
    assert_close(
        f"{arm.key}: C against the Christoffel symbols of M", c_mat, christoffel, FD_TOL, _states(arm, "q", "dq")
    )


def _vee_skew(a):
    """omega of the skew part of a (..., 3, 3)."""
    s = 0.5 * (a - np.swapaxes(a, -1, -2))
    return np.stack([s[..., 2, 1], s[..., 0, 2], s[..., 1, 0]], axis=-1)


def test_jacobian_is_the_derivative_of_forward_kinematics(arm):
    """Column j of the base-frame Jacobian is [d position / dq_j; omega_j] with omega_j from
    (dR/dq_j) R^T = [omega_j]x, both by central differences of fk (h = 1e-5); the tool-frame Jacobian is
    blockdiag(R^T, R^T) of it. A failure names the row (v or omega) and column that differ."""
    q = arm.states["q"]
    n, h, t = arm.n, FD_STEP, arm.numpy
    eye = np.eye(n)
    pos, rot = t.fk(q)
    cols = []
    for j in range(n):
        (pp, rp), (pm, rm) = t.fk(q + h * eye[j]), t.fk(q - h * eye[j])
        v = (pp - pm) / (2 * h)
        w = _vee_skew(np.einsum("bik,bjk->bij", (rp - rm) / (2 * h), rot))
        cols.append(np.concatenate([v, w], axis=1))
    fd = np.stack(cols, axis=2)
    jac = t.jacobian(q)
    assert_close(f"{arm.key}: J against dFK/dq", jac, fd, FD_TOL, _states(arm, "q"))
    rt = np.swapaxes(rot, 1, 2)
    tool = np.concatenate([rt @ jac[:, :3], rt @ jac[:, 3:]], axis=1)
    assert_close(f"{arm.key}: J_tool against blockdiag(R^T, R^T) J", t.jacobian_tool(q), tool, 1e-13)


def test_jacobian_dot_is_the_time_derivative_of_the_jacobian(arm):
    """jacobian_dot(q, dq) is the central difference of jacobian along dq (h = 1e-5), and
    jacobian_dot_times_dq is that times dq. A failure names which and the entry."""
    q, dq = arm.states["q"], arm.states["dq"]
    h, t = FD_STEP, arm.numpy
    fd = (t.jacobian(q + h * dq) - t.jacobian(q - h * dq)) / (2 * h)
    assert_close(f"{arm.key}: J dot against d/dt J", t.jacobian_dot(q, dq), fd, FD_TOL, _states(arm, "q", "dq"))
    assert_close(
        f"{arm.key}: J dot dq against (d/dt J) dq",
        t.jacobian_dot_times_dq(q, dq),
        np.einsum("bij,bj->bi", fd, dq),
        FD_TOL,
        _states(arm, "q", "dq"),
    )


def test_forward_dynamics_inverts_inverse_dynamics(arm):
    """inverse_dynamics(q, dq, forward_dynamics(q, dq, tau)) = tau, and inverse_dynamics(q, dq, ddq) =
    M ddq + C dq + g: the LDL^T solve and the RNEA agree with each other and with M, C dq, g (to 1e-11
    relative to |tau| and |M ddq|: the solve's error grows with cond(M)). A failure names which."""
    s, t = arm.states, arm.numpy
    q, dq, ddq, tau = s["q"], s["dq"], s["ddq"], s["tau"]
    acc = t.forward_dynamics(q, dq, tau)
    m = t.mass_matrix(q)
    back = t.inverse_dynamics(q, dq, acc)
    scale = np.einsum("bij,bj->bi", np.abs(m), np.abs(acc))
    assert_close(
        f"{arm.key}: inverse_dynamics(forward_dynamics(tau))", back, tau, 1e-11, _states(arm, "q", "dq", "tau"), scale
    )
    split = np.einsum("bij,bj->bi", m, ddq) + t.coriolis_torque(q, dq) + t.gravity_torque(q)
    assert_close(f"{arm.key}: RNEA against M ddq + C dq + g", t.inverse_dynamics(q, dq, ddq), split, 1e-12)


def test_momentum_is_m_dq(arm):
    """momentum(q, dq) = mass_matrix(q) dq. A failure names the entry."""
    q, dq = arm.states["q"], arm.states["dq"]
    expected = np.einsum("bij,bj->bi", arm.numpy.mass_matrix(q), dq)
    assert_close(f"{arm.key}: momentum against M dq", arm.numpy.momentum(q, dq), expected, 1e-13)


ENERGY_STATES = 8  # trajectories integrated at once (the numpy functions are batched)
ENERGY_DT, ENERGY_STEPS = 1e-3, 1000
ENERGY_TOL = 5e-5  # relative to the energy scale; see the test's docstring


def _rk4(f, x, v, dt, steps):
    for _ in range(steps):
        x, v = sh.rk4_step(f, x, v, dt)
    return x, v


def test_energy_is_conserved_in_free_fall(arm):
    """With tau = 0 (no friction in the rigid-body model), forward_dynamics conserves kinetic + potential
    energy: ENERGY_STATES seeded starts integrated by RK4 (dt = 1e-3, 1 s), the energy computed by
    Pinocchio (computeKineticEnergy + computePotentialEnergy: an independent route).
    Tolerance: RK4's global error is O(dt^4), and the light wrists of these arms spin up to 55-70 rad/s in
    free fall, so at dt = 1e-3 the drift is integration error of up to ~5e-6 of the energy scale
    (max(|E|, T, |V|, 0.1 m m_total g)): measured at dt = 2e-3 / 1e-3 / 5e-4, max over the starts,
    relative to E0: Panda 9.5e-6 / 6.3e-7 / 4.0e-8, z1 1.7e-4 / 5.2e-6 / 2.7e-7, UR5 6.0e-8 / 1.6e-8 /
    1.4e-9, mixed4 4.0e-9 / 2.5e-10 / 1.6e-11: it falls ~16x per halving, as RK4's does, so it is not a
    model error (which would not shrink with dt). ENERGY_TOL = 5e-5 is 10x the worst. A forward dynamics
    off by a Coriolis term or an inertia breaks the balance by far more (see the report of this suite)."""
    pytest.importorskip("pinocchio")
    p, t = arm.pinocchio, arm.numpy
    q0, dq0 = arm.states["q"][:ENERGY_STATES], arm.states["dq"][:ENERGY_STATES]
    zero = np.zeros_like(q0)
    q1, dq1 = _rk4(lambda x, v: t.forward_dynamics(x, v, zero), q0, dq0, ENERGY_DT, ENERGY_STEPS)
    e0 = np.array([p.energy(q, v) for q, v in zip(q0, dq0)])
    e1 = np.array([p.energy(q, v) for q, v in zip(q1, dq1)])
    kinetic = np.array([p.pin.computeKineticEnergy(p.model, p.data, p.configuration(q), v) for q, v in zip(q0, dq0)])
    potential = e0 - kinetic
    mass = sum(float(b.mass) for b in arm.chain.bodies)
    scale = np.maximum.reduce([np.abs(e0), kinetic, np.abs(potential), np.full_like(e0, mass * 9.81 * 0.1)])
    drift = np.abs(e1 - e0) / scale
    i = int(np.argmax(drift))
    assert drift[i] <= ENERGY_TOL, (
        f"{arm.key}: energy drifts by {drift[i]:.3g} of its scale {scale[i]:.3g} J in {ENERGY_STEPS * ENERGY_DT:g} s "
        f"(start {i}: E0 = {e0[i]!r}, E1 = {e1[i]!r}; q0 = {np.round(q0[i], 4).tolist()})"
    )


# ------------------------------------------------------------------ 3. parameters (numpy API)


def _params(arm, **changes):
    t = arm.numpy
    return t.DEFAULT_PARAMS._replace(**changes)


def test_zero_gravity_parameter_gives_no_gravity_torque(arm):
    """params.gravity = 0: gravity_torque is 0 and inverse_dynamics(q, 0, 0) is 0 at every state (gravity
    enters only through g0). A failure names the entry left."""
    q = arm.states["q"]
    p = _params(arm, gravity=0.0)
    zero = np.zeros_like(q)
    assert np.all(arm.numpy.gravity_torque(q, params=p) == 0.0), f"{arm.key}: g != 0 with gravity = 0"
    assert_close(
        f"{arm.key}: RNEA at rest without gravity", arm.numpy.inverse_dynamics(q, zero, zero, params=p), zero, 1e-15
    )


INERTIAL_FIELDS = ("mass",) + tuple(f"inertia_{a}" for a in ("xx", "xy", "xz", "yy", "yz", "zz"))


def test_dynamics_are_linear_in_the_inertial_parameters(arm):
    """Doubling every mass and inertia (centres of mass kept) doubles M, C, C dq, g and the RNEA torque,
    leaves forward dynamics and the kinematics unchanged (params of the numpy API). A failure names the
    quantity that does not scale."""
    t, s = arm.numpy, arm.states
    q, dq, ddq, tau = s["q"], s["dq"], s["ddq"], s["tau"]
    d = t.DEFAULT_PARAMS
    p2 = d._replace(**{f: tuple(2 * np.asarray(getattr(d, f))) for f in INERTIAL_FIELDS})
    for name, call in {
        "M": lambda p: t.mass_matrix(q, params=p),
        "C": lambda p: t.coriolis_matrix(q, dq, params=p),
        "c": lambda p: t.coriolis_torque(q, dq, params=p),
        "g": lambda p: t.gravity_torque(q, params=p),
        "tau": lambda p: t.inverse_dynamics(q, dq, ddq, params=p),
    }.items():
        one, two = call(d), call(p2)
        assert_close(f"{arm.key}: {name} with masses and inertias doubled", two, 2 * one, 1e-13, None, one)
    assert_close(
        f"{arm.key}: forward dynamics with masses and inertias doubled, tau doubled",
        t.forward_dynamics(q, dq, 2 * tau, params=p2),
        t.forward_dynamics(q, dq, tau, params=d),
        1e-11,
    )
    assert_close(f"{arm.key}: J with masses doubled", t.jacobian(q, params=p2), t.jacobian(q), 0.0)
