"""MuJoCo, loading the same URDF, simulates the same damped free fall as the generated forward dynamics
(issue 14): joint positions agree to 1e-6 (rad, or m for a prismatic joint) over 2 s, RK4 at the same step.

The MuJoCo model is MuJoCo's own URDF importer reading the file's text with only what the comparison
needs changed (`mujoco_urdf`): <visual>, <collision>, <material>, <transmission> and <gazebo> removed;
the joints `load_urdf(lock=...)` locks turned into fixed joints (held at 0 and merged, which is what
lock means); every chain joint's <dynamics> replaced by the damping chosen here and friction 0 (URDF
friction becomes MuJoCo frictionloss, a constraint our rigid-body model does not have); and a
<mujoco> block: compiler discardvisual, fusestatic="false" (fixed links stay bodies of their own, so the
merge is MuJoCo's composite-rigid-body sum, not ours), balanceinertia="false", inertiafromgeom="false"
(the URDF inertials, nothing from geometry); option timestep, RK4, contacts and joint limits disabled
(no constraint of any kind: asserted at every step), energy enabled. Gravity is MuJoCo's default
(0 0 -9.81) and armature 0: asserted, not set.

Ours: the numpy module generated from `load_urdf` of the unchanged file (derive.codegen.generate, once
per session per robot, shared with tests/test_spatial_dynamics.py), `forward_dynamics(q, dq, -b dq)` integrated by classical RK4 with MuJoCo's step.
Pinocchio's `aba` from the same file, integrated the same way, is a third trajectory, reported (not
asserted) when ours and MuJoCo's disagree, to tell whose model differs.

Robots: the Panda (fingers locked), the UR5 (tip tool0), tests/data/urdf/mixed4.urdf (a prismatic joint
along -z, a continuous joint, off-axis axes, fixed links with mass mid-chain and at the end, a moving
link without <inertial>, a locked revolute joint).
"""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent
if str(TESTS) not in sys.path:
    sys.path.insert(0, str(TESTS))

import urdf_helpers  # noqa: E402
from spatial_helpers import rk4_step  # noqa: E402

mujoco = pytest.importorskip("mujoco")

ROBOTS = ("panda", "ur5", "mixed4")
DT = 1e-3  # s, both integrators
STEPS = 2000  # 2 s
TOLERANCE = 1e-6  # rad (m for a prismatic joint), max |q_ours - q_mujoco| over the 2 s
DAMPING = {"revolute": 0.5, "prismatic": 2.0}  # N m s/rad, N s/m: injected into both (URDF's are tiny or absent)
GRAVITY = 9.81
# Energy drift without damping over 2 s, relative to the largest kinetic energy reached: RK4's own error at
# 1 ms, measured 6.7e-7 on the Panda (85 J; 4.4e-8 at 0.5 ms: fourth order), 2.7e-10 on the UR5, 2.4e-10
# on mixed4, the same for MuJoCo to 1e-14. The bound is 3x the Panda's; ours and MuJoCo's energy curves
# must moreover agree with each other to 1e-10 (both integrators make the same error).
ENERGY_DRIFT = 2e-6
ENERGY_CURVES = 1e-10


def mujoco_urdf(path: Path, chain, damping: np.ndarray) -> str:
    """The URDF's text for MuJoCo's importer: see the module docstring for every change."""
    root = ET.parse(path).getroot()
    for child in list(root):
        if child.tag in ("material", "transmission", "gazebo", "mujoco"):
            root.remove(child)
    for link in root.iter("link"):
        for child in list(link):
            if child.tag in ("visual", "collision"):
                link.remove(child)
    chain_joints = [j.name for j in chain.joints]
    for joint in root.iter("joint"):
        name = joint.get("name")
        if name in chain.locked:
            joint.set("type", "fixed")
        for dynamics in joint.findall("dynamics"):
            joint.remove(dynamics)
        if name in chain_joints:
            b = float(damping[chain_joints.index(name)])
            ET.SubElement(joint, "dynamics", damping=repr(b), friction="0")
    block = ET.Element("mujoco")
    ET.SubElement(
        block,
        "compiler",
        angle="radian",
        discardvisual="true",
        fusestatic="false",
        balanceinertia="false",
        inertiafromgeom="false",
        strippath="false",
    )
    option = ET.SubElement(block, "option", timestep=repr(DT), integrator="RK4")
    ET.SubElement(option, "flag", contact="disable", limit="disable", energy="enable")
    root.insert(0, block)
    return ET.tostring(root, encoding="unicode")


def rk4(acceleration, q0: np.ndarray, dq0: np.ndarray, steps: int = STEPS, dt: float = DT):
    """Classical RK4 on (q, dq) with ddq = acceleration(q, dq) (batched rows): (q, dq) of shape (steps + 1, ...)."""
    q, dq = np.array(q0, dtype=float), np.array(dq0, dtype=float)
    qs, dqs = [q], [dq]
    for _ in range(steps):
        q, dq = rk4_step(acceleration, q, dq, dt)
        qs.append(q)
        dqs.append(dq)
    return np.array(qs), np.array(dqs)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def potential_energy(chain, q: np.ndarray) -> float:
    """Sum of m g z_com over the chain's bodies, from the Chain's own placements (base frame = world)."""
    rotation, position, energy = np.eye(3), np.zeros(3), 0.0
    for joint, body, qi in zip(chain.joints, chain.bodies, q):
        origin = np.array([float(x) for x in joint.origin.rotation]).reshape(3, 3)
        axis = np.array([float(x) for x in joint.axis])
        position = position + rotation @ np.array([float(x) for x in joint.origin.translation])
        rotation = rotation @ origin
        if joint.kind == "prismatic":
            position = position + rotation @ (axis * qi)
        else:
            rotation = rotation @ _rotation(axis, qi)
        com = position + rotation @ np.array([float(x) for x in body.com])
        energy += float(body.mass) * float(chain.gravity) * com[2]
    return energy


@dataclass
class Robot:
    key: str
    path: Path
    chain: object
    numpy: object  # the generated module

    @property
    def n(self) -> int:
        return self.chain.dof

    @cached_property
    def damping(self) -> np.ndarray:
        return np.array([DAMPING[j.kind] for j in self.chain.joints])

    @cached_property
    def xml(self) -> str:
        return mujoco_urdf(self.path, self.chain, self.damping)

    @cached_property
    def model(self):
        return mujoco.MjModel.from_xml_string(self.xml)

    @cached_property
    def initial(self) -> tuple[np.ndarray, np.ndarray]:
        """A seeded q0 in the middle half of each joint's limits (+-pi when none), dq0 small (0.5 rad/s, 0.1 m/s)."""
        rng = np.random.default_rng(sum(map(ord, self.key)))
        lo = np.array([float(j.lower) if j.lower is not None else -np.pi for j in self.chain.joints])
        hi = np.array([float(j.upper) if j.upper is not None else np.pi for j in self.chain.joints])
        q0 = lo + (hi - lo) * rng.uniform(0.25, 0.75, self.n)
        scale = np.array([0.1 if j.kind == "prismatic" else 0.5 for j in self.chain.joints])
        return q0, scale * rng.uniform(-1, 1, self.n)

    def ours(self, damping_rows: np.ndarray, params=None):
        """Our trajectories (steps + 1, rows, n) from the initial state, one row per damping vector."""
        q0, dq0 = self.initial
        rows = len(damping_rows)
        fd = self.numpy.forward_dynamics
        return rk4(
            lambda q, dq: fd(q, dq, -damping_rows * dq, params=params), np.tile(q0, (rows, 1)), np.tile(dq0, (rows, 1))
        )

    @cached_property
    def trajectories(self) -> dict:
        """{'ours', 'mujoco'}: {damped: (q, dq)}, damped True with self.damping, False with 0 (Pinocchio's
        trajectory, pinocchio_run, only when a comparison fails: it says whose model is off)."""
        q, dq = self.ours(np.array([self.damping, 0 * self.damping]))
        out = {"ours": {True: (q[:, 0], dq[:, 0]), False: (q[:, 1], dq[:, 1])}, "mujoco": {}}
        for damped in (True, False):
            out["mujoco"][damped] = self.mujoco_run(damped)
        return out

    def mujoco_run(self, damped: bool):
        """MuJoCo's trajectory (q, dq, total energy), mj_step with RK4; no constraint at any step."""
        model = self.model
        saved = model.dof_damping.copy()
        if not damped:
            model.dof_damping[:] = 0
        try:
            data = mujoco.MjData(model)
            data.qpos[:], data.qvel[:] = self.initial
            qs, dqs = [data.qpos.copy()], [data.qvel.copy()]
            for step in range(STEPS):
                mujoco.mj_step(model, data)
                assert data.nefc == 0, f"{self.key}: MuJoCo has {data.nefc} constraint rows at step {step + 1}"
                qs.append(data.qpos.copy())
                dqs.append(data.qvel.copy())
        finally:
            model.dof_damping[:] = saved
        q, dq = np.array(qs), np.array(dqs)
        return q, dq, self.mujoco_energy(q, dq).sum(axis=1)

    def pinocchio_run(self, damped: bool):
        """Pinocchio's aba of the same file (locked joints reduced at 0), integrated like ours: (q, dq)."""
        from spatial_helpers import PinocchioArm

        pin_arm = PinocchioArm(self.path, self.chain)
        pin, model, data = pin_arm.pin, pin_arm.model, pin_arm.data
        b = self.damping if damped else 0 * self.damping
        return rk4(lambda q, dq: pin.aba(model, data, pin_arm.configuration(q), dq, -b * dq), *self.initial)

    def mujoco_energy(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """MuJoCo's (potential, kinetic) energy (mj_energyPos, mj_energyVel via mj_forward) at each state (rows)."""
        data = mujoco.MjData(self.model)
        out = []
        for x, v in zip(q, dq):
            data.qpos[:], data.qvel[:] = x, v
            mujoco.mj_forward(self.model, data)
            out.append(data.energy.copy())
        return np.array(out)


class Robots:
    """Each robot's generated numpy module, from the session's spatial_bank (tests/spatial_helpers.Bank:
    derive.codegen.generate, every target, shared with tests/test_spatial_dynamics.py)."""

    def __init__(self, bank):
        self.bank, self.robots = bank, {}

    def __call__(self, key: str) -> Robot:
        if key not in self.robots:
            from armgen.modules import import_generated
            from derive.urdf import load_urdf

            path, kwargs = urdf_helpers.arm(key)
            chain = load_urdf(path, **kwargs)
            folder, info = self.bank.get(key)
            if "error" in info:
                pytest.fail(info["error"])
            module = import_generated(folder / "python" / f"{chain.name}.py", f"_spatial_mujoco_{key}")
            self.robots[key] = Robot(key, path, chain, module)
        return self.robots[key]


@pytest.fixture(scope="session")
def robots(spatial_bank) -> Robots:
    return Robots(spatial_bank)


def _worst(delta: np.ndarray, chain) -> str:
    """Where max |delta| (steps + 1, n) is: value, time, joint."""
    step, joint = np.unravel_index(np.argmax(np.abs(delta)), delta.shape)
    return f"{np.abs(delta).max():.3g} at t = {step * DT:.3f} s, joint {chain.joints[joint].name}"


# ------------------------------------------------------------------ the MuJoCo model is the one specified


@pytest.mark.parametrize("key", ROBOTS)
def test_mujoco_reads_the_urdf_as_the_chain(robots, key, tmp_path):
    """MuJoCo's URDF import of the stripped file has exactly our chain's joints, in our order (qpos index i
    = chain joint i), of the same kinds and axes, the injected damping and no armature, frictionloss,
    contact or limit; gravity (0, 0, -9.81), RK4 at DT; the same moving mass (the subtree below the first
    joint: locked and fixed links included); and our own reader reads the same damping from that text.
    A failure names the field that differs: the trajectories below would then compare different plants."""
    robot = robots(key)
    model, chain = robot.model, robot.chain
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == [j.name for j in chain.joints], f"{key}: MuJoCo's joints {names}"
    assert model.nq == model.nv == chain.dof
    kinds = {int(mujoco.mjtJoint.mjJNT_HINGE): "revolute", int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}
    for i, joint in enumerate(chain.joints):
        assert model.jnt_qposadr[i] == i and model.jnt_dofadr[i] == i, f"{key}: {joint.name} is not at index {i}"
        assert kinds.get(int(model.jnt_type[i])) == joint.kind, f"{key}: {joint.name} type {model.jnt_type[i]}"
        # MuJoCo gives the axis in the child body's frame, which is the URDF joint frame: ours
        np.testing.assert_allclose(model.jnt_axis[i], [float(a) for a in joint.axis], atol=1e-15, err_msg=joint.name)
    np.testing.assert_array_equal(model.dof_damping, robot.damping)
    np.testing.assert_array_equal(model.dof_armature, 0)
    np.testing.assert_array_equal(model.dof_frictionloss, 0)
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -GRAVITY])
    assert float(chain.gravity) == GRAVITY
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and model.opt.timestep == DT
    for flag in (mujoco.mjtDisableBit.mjDSBL_CONTACT, mujoco.mjtDisableBit.mjDSBL_LIMIT):
        assert model.opt.disableflags & flag, f"{key}: {flag.name} is not set"
    assert model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_ENERGY
    assert model.ngeom == 0, f"{key}: MuJoCo kept {model.ngeom} geoms"
    moving = float(model.body_subtreemass[model.jnt_bodyid[0]])
    ours = sum(float(b.mass) for b in chain.bodies)
    assert moving == pytest.approx(ours, rel=1e-14), f"{key}: moving mass MuJoCo {moving} kg, ours {ours} kg"

    from derive.urdf import load_urdf

    text = tmp_path / f"{key}.urdf"
    text.write_text(robot.xml, encoding="utf-8")
    _, kwargs = urdf_helpers.arm(key)
    kwargs.pop("lock", None)  # the locked joints are fixed in the text
    reread = load_urdf(text, **kwargs)
    assert [float(j.damping) for j in reread.joints] == list(robot.damping)
    assert reread.bodies == chain.bodies, f"{key}: our reader merges the stripped text differently"


# ------------------------------------------------------------------ the fact: the same damped free fall


@pytest.mark.parametrize("key", ROBOTS)
def test_damped_free_fall_matches_mujoco(robots, key):
    """Free fall with joint damping tau = -b dq from a seeded state, RK4 at 1 ms for 2 s: our generated
    forward dynamics and MuJoCo (the same URDF) give joint positions within 1e-6 (measured: ~1e-14).
    A failure means the two plants differ (inertia convention, merged fixed links, axis, damping sign);
    the message gives Pinocchio's aba trajectory's distance from each, which says whose model is off."""
    robot = robots(key)
    traj = robot.trajectories
    ours, theirs = traj["ours"][True][0], traj["mujoco"][True][0]
    moved = np.ptp(theirs, axis=0)
    assert moved.max() > 0.1, f"{key}: the arm hardly moved ({moved}): the comparison would prove little"
    delta = ours - theirs
    if np.abs(delta).max() >= TOLERANCE:
        pin = robot.pinocchio_run(True)[0]
        raise AssertionError(
            f"{key}: |q_ours - q_mujoco| = {_worst(delta, robot.chain)}; Pinocchio's aba vs ours "
            f"{_worst(pin - ours, robot.chain)}, vs MuJoCo {_worst(pin - theirs, robot.chain)}"
        )


@pytest.mark.parametrize("key", ROBOTS)
def test_undamped_free_fall_matches_mujoco(robots, key):
    """The same without damping (b = 0): joint positions within 1e-6 over 2 s. A failure with the damped
    test passing points at the damping (only this one would pass if both plants lacked it)."""
    robot = robots(key)
    traj = robot.trajectories
    delta = traj["ours"][False][0] - traj["mujoco"][False][0]
    assert np.abs(delta).max() < TOLERANCE, f"{key}: |q_ours - q_mujoco| = {_worst(delta, robot.chain)}"


# ------------------------------------------------------------------ energy


@pytest.mark.parametrize("key", ROBOTS)
def test_energy_conserved_without_damping(robots, key):
    """With b = 0 the total energy is conserved to RK4's error by both: MuJoCo's (mj_energyPos +
    mj_energyVel, energy flag on) along its trajectory, and ours (kinetic 1/2 dq . momentum(q, dq) of the
    generated code, potential sum m g z_com from the Chain's placements, whose gradient is checked to be
    the generated gravity_torque) along ours: drift below ENERGY_DRIFT of the largest kinetic energy, and
    the two drift curves alike to 1e-10. MuJoCo's energies at our states equal ours (kinetic, and potential
    up to MuJoCo's constant for the fixed base) to 1e-12. A failure names which energy drifts or which part
    differs: energy not conserved by a model is an M, C and g that do not belong together."""
    robot = robots(key)
    chain, numpy_module = robot.chain, robot.numpy
    q, dq = robot.trajectories["ours"][False]
    kinetic = 0.5 * np.einsum("ti,ti->t", dq, numpy_module.momentum(q, dq))
    potential = np.array([potential_energy(chain, x) for x in q])
    scale = kinetic.max()
    assert scale > 1e-2, f"{key}: kinetic energy stays at {scale} J: nothing to conserve"

    # our potential is the one the generated code's gravity derives from: g = dV/dq (central differences)
    h = 1e-6
    for x in q[:: STEPS // 4]:
        grad = [
            (potential_energy(chain, x + h * e) - potential_energy(chain, x - h * e)) / (2 * h) for e in np.eye(robot.n)
        ]
        np.testing.assert_allclose(grad, numpy_module.gravity_torque(x), atol=1e-6, err_msg=f"{key}: dV/dq != g(q)")

    theirs = robot.mujoco_energy(q, dq)
    kinetic_error = np.abs(theirs[:, 1] - kinetic).max() / scale
    assert kinetic_error < 1e-12, (
        f"{key}: MuJoCo's kinetic energy at our states differs by {kinetic_error:.3g} of {scale:.4g} J"
    )
    potential_error = np.abs((theirs[:, 0] - theirs[0, 0]) - (potential - potential[0])).max() / scale
    assert potential_error < 1e-12, (
        f"{key}: MuJoCo's potential energy change at our states differs by {potential_error:.3g}"
    )

    ours = kinetic + potential
    drift = np.abs(ours - ours[0]).max() / scale
    assert drift < ENERGY_DRIFT, f"{key}: our energy drifts by {drift:.3g} of max kinetic {scale:.4g} J"
    energy = robot.trajectories["mujoco"][False][2]
    drift = np.abs(energy - energy[0]).max() / scale
    assert drift < ENERGY_DRIFT, f"{key}: MuJoCo's energy drifts by {drift:.3g} of max kinetic {scale:.4g} J"
    apart = np.abs((ours - ours[0]) - (energy - energy[0])).max() / scale
    assert apart < ENERGY_CURVES, f"{key}: our and MuJoCo's energy drifts differ by {apart:.3g} of {scale:.4g} J"


@pytest.mark.parametrize("key", ROBOTS)
def test_damped_energy_balance(robots, key):
    """With damping, both lose exactly the dissipated work: E(t) - E(0) = -int_0^t sum b_i dq_i^2 (Simpson on
    the 1 ms samples) to 1e-8 of the dissipated total, ours (energy as above) and MuJoCo's. A failure
    with the free fall passing is impossible unless the damping differs in size or sign in both alike."""
    robot = robots(key)
    chain, b = robot.chain, robot.damping
    for who in ("ours", "mujoco"):
        q, dq = robot.trajectories[who][True][:2]
        if who == "ours":
            kinetic = 0.5 * np.einsum("ti,ti->t", dq, robot.numpy.momentum(q, dq))
            energy = kinetic + np.array([potential_energy(chain, x) for x in q])
        else:
            energy = robot.trajectories["mujoco"][True][2]
        power = (b * dq * dq).sum(axis=1)
        # Simpson over pairs of steps: every even sample
        work = np.concatenate([[0.0], np.cumsum(DT / 3 * (power[0:-1:2] + 4 * power[1::2] + power[2::2]))])
        lost = energy[::2] - energy[0]
        assert work[-1] > 1e-2, f"{key}: only {work[-1]} J dissipated"
        error = np.abs(lost + work).max() / work[-1]
        assert error < 1e-8, f"{who} ({key}): energy change + dissipated work = {error:.3g} of {work[-1]:.4g} J"
