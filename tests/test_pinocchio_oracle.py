"""Independent oracle: Pinocchio (an established rigid-body library) builds the
same arm from the robot file, and M, C, C q', g, forward dynamics, the TCP pose,
Jacobian and J dot q' agree with the SymPy derivation to 1e-10 at N_STATES
seeded random states: for the report's arm, the 4-link unequal arm and a
5-link arm with unequal links."""

from __future__ import annotations

import numpy as np
import pytest
from derive_helpers import ARM3, ARM4, NumericArm, arm, assert_close, at, random_states

from derive import parse_robot

pin = pytest.importorskip("pinocchio")

TOL = 1e-10


def pinocchio_arm(robot):
    """A planar chain of revolute-z joints along x; the TCP frame at the last tip."""
    pm = pin.Model()
    parent, offset = 0, 0.0
    for i, link in enumerate(robot.links):
        joint = pm.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0])), f"q{i + 1}")
        # Ixx, Iyy never act in planar motion; any positive values make a valid body.
        inertia = pin.Inertia(
            float(link.mass), np.array([float(link.com), 0.0, 0.0]), np.diag([1e-3, 1e-3, float(link.inertia)])
        )
        pm.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
        parent, offset = joint, float(link.length)
    tcp = pm.addFrame(
        pin.Frame("tcp", parent, 0, pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0])), pin.FrameType.OP_FRAME)
    )
    pm.gravity.linear = np.array([0.0, -float(robot.gravity), 0.0])
    return pm, tcp


FIVE_LINKS = {
    "name": "arm5",
    "gravity": 9.81,
    "links": [
        {"length": length, "mass": mass, "com": com, "inertia": inertia, "damping": 0.1}
        for length, mass, com, inertia in [
            (0.5, 5.0, 0.2, 0.1),
            (0.35, 3.0, 0.2, 0.04),
            (0.3, 2.0, 0.1, 0.02),
            (0.2, 1.0, 0.12, 0.004),
            (0.1, 0.4, 0.05, 0.0005),
        ]
    ],
}


def _numeric_arm(which: str) -> NumericArm:
    if which == "arm5":
        return NumericArm(parse_robot(FIVE_LINKS, "<arm5>"))
    return arm({"arm3": ARM3, "arm4": ARM4}[which])


@pytest.mark.parametrize("which, count", [("arm3", 100), ("arm4", 100), ("arm5", 25)])
def test_model_agrees_with_pinocchio(which, count):
    a = _numeric_arm(which)
    pm, tcp = pinocchio_arm(a.robot)
    data = pm.createData()
    mass, cor, grav = a.fn("mass_matrix", "q"), a.fn("coriolis_matrix", "q", "dq"), a.fn("gravity_torque", "q")
    fd, fk, jac = a.fn("forward_dynamics", "q", "dq", "tau"), a.fn("fk", "q"), a.fn("jacobian", "q")
    jdot_dq = a.fn("jacobian_dot_times_dq", "q", "dq")
    rng = np.random.default_rng(31)
    for q, dq in random_states(a.n, count=count, seed=32):
        where = at(q, dq)
        m_pin = pin.crba(pm, data, q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T  # crba fills the upper triangle
        assert_close("M", mass(q), m_pin, atol=TOL, where=where)
        g_pin = pin.computeGeneralizedGravity(pm, data, q)
        assert_close("g", grav(q), g_pin, atol=TOL, where=where)
        c = cor(q, dq)
        assert_close("C dq", c @ dq, pin.nonLinearEffects(pm, data, q, dq) - g_pin, atol=TOL, where=where)
        # Pinocchio's C is the Christoffel-consistent one too, so the matrices agree entrywise.
        assert_close("C", c, pin.computeCoriolisMatrix(pm, data, q, dq), atol=TOL, where=where)
        tau = rng.uniform(-10, 10, a.n)
        assert_close("ddq", fd(q, dq, tau), pin.aba(pm, data, q, dq, tau), atol=1e-9, where=where)

        pin.forwardKinematics(pm, data, q, dq, np.zeros(a.n))
        pin.updateFramePlacements(pm, data)
        placement = data.oMf[tcp]
        pose_pin = [
            placement.translation[0],
            placement.translation[1],
            np.arctan2(placement.rotation[1, 0], placement.rotation[0, 0]),
        ]
        pose = fk(q)
        pose[2] = np.arctan2(np.sin(pose[2]), np.cos(pose[2]))  # phi is unwrapped in the model
        assert_close("fk", pose, pose_pin, atol=TOL, where=where)
        j_pin = pin.computeFrameJacobian(pm, data, q, tcp, pin.LOCAL_WORLD_ALIGNED)[[0, 1, 5]]
        assert_close("J", jac(q), j_pin, atol=TOL, where=where)
        acc = pin.getFrameClassicalAcceleration(pm, data, tcp, pin.LOCAL_WORLD_ALIGNED)
        assert_close("J dot dq", jdot_dq(q, dq), [acc.linear[0], acc.linear[1], acc.angular[2]], atol=TOL, where=where)
