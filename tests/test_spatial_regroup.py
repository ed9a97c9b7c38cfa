"""The regrouped inertial parameters (derive/spatial/regroup.py) move the dynamics of no chain: with
Pinocchio as the oracle, inverse dynamics, M(q) and g(q) of a chain with each body's own parameters and
with the regrouped ones agree, on seeded random chains of every joint kind the regrouping treats
differently (revolute about a coordinate axis, about a general axis, prismatic; a vertical and a
horizontal first joint). And the regrouping leaves the zeros it promises (no mass on a revolute joint's
body, no first moment along its axis, one diagonal entry less).

Pinocchio's inertia needs a positive mass, and a regrouped body may have none, so each set is given to
it shifted by one same physical body per link (the dynamics are linear in the parameters):
tau(p) = tau(p + d) - tau(d).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from derive.spatial.chain import PRISMATIC, REVOLUTE, Chain, Inertial, Joint, Pose
from derive.spatial.regroup import regroup

pin = pytest.importorskip("pinocchio")

GRAVITY = 9.81
STATES = 20
TOL = 1e-10  # relative to the largest entry of the compared quantity


def _rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _axis(rng, kind: str) -> np.ndarray:
    if kind == "general":
        a = rng.normal(size=3)
        return a / np.linalg.norm(a)
    k = int(rng.integers(3))
    return np.eye(3)[k] * rng.choice([-1.0, 1.0])


def _chain(rng, kinds: list[tuple[str, str]], first_vertical: bool):
    """A Chain of float entries (joint kinds and axis kinds as given), and each body's own (m, h, I_o)."""
    joints, bodies, own = [], [], []
    for i, (kind, axis_kind) in enumerate(kinds):
        rot = np.eye(3) if (i == 0 and first_vertical) else _rotation(rng)
        axis = np.array([0.0, 0.0, 1.0]) if (i == 0 and first_vertical) else _axis(rng, axis_kind)
        origin = Pose(tuple(sp.Float(x) for x in rot.ravel()), tuple(sp.Float(x) for x in rng.uniform(-0.4, 0.4, 3)))
        joints.append(Joint(f"j{i}", kind, origin, tuple(sp.Float(x) for x in axis), sp.Integer(0), sp.Integer(0)))
        m = rng.uniform(0.5, 3.0)
        c = rng.uniform(-0.2, 0.2, 3)
        b = rng.normal(size=(3, 3)) * 0.1
        i_c = b @ b.T + 0.01 * np.eye(3)
        i_o = i_c + m * (c @ c * np.eye(3) - np.outer(c, c))
        bodies.append(Inertial(sp.Float(m), tuple(map(sp.Float, c)), tuple(map(sp.Float, i_c[np.triu_indices(3)]))))
        own.append((sp.Float(m), tuple(sp.Float(m * x) for x in c), tuple(map(sp.Float, i_o.ravel()))))
    chain = Chain("toy", "<toy>", "base", "tip", tuple(joints), tuple(bodies), Pose.identity(), sp.Float(GRAVITY))
    return chain, own


def _pinocchio(chain: Chain, params) -> pin.Model:
    """The chain in Pinocchio with body i's (m, h, I_o) about its origin, plus one unit body (shift)."""
    model = pin.Model()
    parent = 0
    for joint, (m, h, i_o) in zip(chain.joints, params):
        axis = np.array([float(x) for x in joint.axis])
        jm = pin.JointModelRevoluteUnaligned(axis) if joint.kind == REVOLUTE else pin.JointModelPrismaticUnaligned(axis)
        rot = np.array([float(x) for x in joint.origin.rotation]).reshape(3, 3)
        placement = pin.SE3(rot, np.array([float(x) for x in joint.origin.translation]))
        parent = model.addJoint(parent, jm, placement, joint.name)
        i_o = np.array([float(x) for x in i_o]).reshape(3, 3) + np.eye(3)
        dyn = np.array(
            [float(m) + 1.0, *map(float, h), i_o[0, 0], i_o[0, 1], i_o[1, 1], i_o[0, 2], i_o[1, 2], i_o[2, 2]]
        )
        model.appendBodyToJoint(parent, pin.Inertia.FromDynamicParameters(dyn), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -GRAVITY])
    return model


def _shift_only(chain: Chain):
    zero = sp.Integer(0)
    return [(zero, (zero,) * 3, (zero,) * 9) for _ in chain.joints]


def _dynamics(model: pin.Model, q, dq, ddq) -> dict[str, np.ndarray]:
    data = model.createData()
    m = pin.crba(model, data, q)
    return {
        "tau": pin.rnea(model, data, q, dq, ddq).copy(),
        "M": np.triu(m) + np.triu(m, 1).T,
        "g": pin.computeGeneralizedGravity(model, data, q).copy(),
    }


CASES = {
    "revolute, coordinate axes, vertical first": ([(REVOLUTE, "coordinate")] * 6, True),
    "revolute, general axes, horizontal first": ([(REVOLUTE, "general")] * 5, False),
    "mixed with prismatic, vertical first": (
        [(REVOLUTE, "coordinate"), (PRISMATIC, "coordinate"), (REVOLUTE, "general"), (PRISMATIC, "general")]
        + [(REVOLUTE, "coordinate")] * 2,
        True,
    ),
    "prismatic first": ([(PRISMATIC, "general"), (REVOLUTE, "coordinate"), (REVOLUTE, "general")], False),
}


@pytest.mark.parametrize("case", list(CASES))
def test_regrouped_parameters_give_the_same_tau_M_and_g_in_pinocchio(case):
    """tau(q, dq, ddq), M(q) and g(q) of the regrouped parameters equal those of each body's own, at 20
    seeded states to 1e-10 relative. A failure names the quantity: a part moved that the joint's motion
    does see, or moved through the wrong origin (a shift term or a rotation), or a first-body term
    dropped that gravity or the spin about the axis needs."""
    kinds, vertical = CASES[case]
    rng = np.random.default_rng(sum(map(ord, case)))
    chain, own = _chain(rng, kinds, vertical)
    origins = [(j.origin.rotation, j.origin.translation) for j in chain.joints]
    grouped = regroup(chain, origins, own)
    models = {name: _pinocchio(chain, p) for name, p in (("own", own), ("regrouped", grouped))}
    shift = _pinocchio(chain, _shift_only(chain))
    n = chain.dof
    for _ in range(STATES):
        q, dq, ddq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, n)
        base = _dynamics(shift, q, dq, ddq)
        got = {name: {k: v - base[k] for k, v in _dynamics(m, q, dq, ddq).items()} for name, m in models.items()}
        for k in ("tau", "M", "g"):
            expected, actual = got["own"][k], got["regrouped"][k]
            scale = max(1.0, float(np.max(np.abs(expected))))
            err = float(np.max(np.abs(actual - expected)))
            assert err <= TOL * scale, f"{case}: {k} differs by {err:.3g} (scale {scale:.3g}) at q={q}, dq={dq}"


def _zero(x) -> bool:
    return sp.sympify(x).is_zero is True


def test_regrouping_leaves_the_zeros_it_promises():
    """Revolute bodies after the first keep no mass and no first moment along their axis; about a
    coordinate axis one more diagonal inertia entry is exactly 0; prismatic bodies keep no inertia; the
    first body of a vertical revolute joint keeps only the spin inertia about its axis. A failure
    names the body and the entry the regrouping should have emptied (a lost saving, not a wrong
    answer: the test above checks the answers)."""
    kinds, vertical = CASES["mixed with prismatic, vertical first"]
    rng = np.random.default_rng(7)
    chain, own = _chain(rng, kinds, vertical)
    grouped = regroup(chain, [(j.origin.rotation, j.origin.translation) for j in chain.joints], own)
    for i, (joint, (m, h, i_o)) in enumerate(zip(chain.joints, grouped)):
        a = [float(x) for x in joint.axis]
        if joint.kind == PRISMATIC:
            assert all(_zero(x) for x in i_o), f"body {i} (prismatic) keeps inertia {i_o}"
            continue
        assert _zero(m), f"body {i} (revolute) keeps mass {m}"
        along = sum(float(x) * y for x, y in zip(h, a))
        assert abs(along) < 1e-14, f"body {i}: first moment along the axis {along}"
        if i == 0:
            nonzero = [k for k in range(9) if not _zero(i_o[k])]
            assert nonzero == [8] and all(_zero(x) for x in h), f"body 0 keeps h={h}, I_o entries {nonzero}"
        elif sum(x != 0 for x in a) == 1:
            diagonal = [i_o[4 * k] for k in range(3)]
            assert sum(_zero(x) for x in diagonal) == 1, f"body {i}: diagonal {diagonal}, axis {a}"
