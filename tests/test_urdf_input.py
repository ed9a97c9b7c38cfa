"""The URDF reader (derive/urdf.py, rules in docs/urdf_input.md): the chains it reads from real arms and from
this repository's files agree with Pinocchio's model of the same file (bodies after merging fixed and locked
links, joint placements, axes, the tool frame); every value stays exact; the report's arm as a URDF holds the
YAML's values; and every bad file or argument is refused in one line naming the file and the field."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from derive.robot import load_robot
from derive.spatial.chain import PRISMATIC, REVOLUTE, Pose
from derive.urdf import UrdfFileError, cos_sin, load_urdf, rpy_rotation
from tests.urdf_helpers import ARMS, PANDA_FINGERS, ROOT, arm, example_robot

TOL = 1e-12


def _f(values) -> np.ndarray:
    return np.array([float(v) for v in values], dtype=float)


def _pinocchio(path, lock=()):
    """Pinocchio's model of the file, the joints named in `lock` held at their neutral value (0) and merged."""
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(path))
    if lock:
        model = pin.buildReducedModel(model, [model.getJointId(n) for n in lock], pin.neutral(model))
    return pin, model


def _pinocchio_axes(pin, model) -> list[tuple[str, np.ndarray]]:
    """Each joint's kind and unit axis in its own frame, from its motion subspace at q = 0 (whatever joint
    model Pinocchio chose: RZ, RevoluteUnaligned, PrismaticUnaligned, RUBZ, ...)."""
    data = model.createData()
    q = pin.neutral(model)
    out = []
    for i in range(1, model.njoints):
        jacobian = pin.computeJointJacobian(model, data, q, i)  # in joint i's own frame
        column = jacobian[:, model.joints[i].idx_v]
        linear, angular = column[:3], column[3:]
        out.append((PRISMATIC, linear) if np.linalg.norm(angular) < 1e-15 else (REVOLUTE, angular))
    return out


@pytest.mark.parametrize("key", ARMS)
def test_chain_agrees_with_pinocchio(key):
    """Per body, mass, centre of mass and rotational inertia about the com (fixed links and locked joints'
    subtrees merged) and, per joint, its placement in the parent body's frame, its kind and its axis, and the
    tool frame in the last body's frame, all equal Pinocchio's for the same URDF to 1e-12. A failure means the
    merging (parallel axes, frames composed in the wrong order), the rpy convention or the axis handling
    differs from URDF's as Pinocchio reads it."""
    path, kwargs = arm(key)
    chain = load_urdf(path, **kwargs)
    pin, model = _pinocchio(path, kwargs.get("lock", ()))
    assert model.njoints - 1 == chain.dof
    for i, (joint, body, (kind, axis)) in enumerate(zip(chain.joints, chain.bodies, _pinocchio_axes(pin, model)), 1):
        assert model.names[i] == joint.name
        inertia, placement = model.inertias[i], model.jointPlacements[i]
        assert abs(inertia.mass - float(body.mass)) < TOL, joint.name
        np.testing.assert_allclose(inertia.lever, _f(body.com), rtol=0, atol=TOL, err_msg=joint.name)
        np.testing.assert_allclose(
            inertia.inertia, np.array(body.tensor(), dtype=float), rtol=0, atol=TOL, err_msg=joint.name
        )
        np.testing.assert_allclose(
            placement.rotation, np.array(joint.origin.matrix(), dtype=float), rtol=0, atol=TOL, err_msg=joint.name
        )
        np.testing.assert_allclose(placement.translation, _f(joint.origin.translation), rtol=0, atol=TOL)
        assert kind == joint.kind, joint.name
        np.testing.assert_allclose(axis, _f(sp.N(a, 20) for a in joint.axis), rtol=0, atol=TOL, err_msg=joint.name)
    frame = model.frames[model.getFrameId(chain.tip)]
    assert frame.parentJoint == chain.dof
    np.testing.assert_allclose(frame.placement.rotation, np.array(chain.tool.matrix(), dtype=float), atol=TOL)
    np.testing.assert_allclose(frame.placement.translation, _f(chain.tool.translation), rtol=0, atol=TOL)


@pytest.mark.parametrize("key", ARMS)
def test_values_are_exact(key):
    """Every placement, inertial value, limit and gravity is an exact SymPy rational and every axis an exact
    algebraic number (no Float, no cos(...) call that would reach generated code), each rotation is orthonormal
    to 1e-35 (40-digit cos/sin), and reading twice gives the same chain. A failure means a double crept in."""
    path, kwargs = arm(key)
    chain = load_urdf(path, **kwargs)
    for joint in chain.joints:
        values = [*joint.origin.rotation, *joint.origin.translation, joint.damping, joint.friction]
        values += [v for v in (joint.lower, joint.upper, joint.effort, joint.velocity) if v is not None]
        assert all(isinstance(v, sp.Rational) for v in values), joint.name
        assert all(a.is_algebraic and not a.atoms(sp.Float, sp.Function) for a in joint.axis), joint.name
        assert sp.simplify(sum(a**2 for a in joint.axis)) == 1
        r = joint.origin.matrix()
        assert max(abs(x) for x in r * r.T - sp.eye(3)) < sp.Rational(1, 10**35), joint.name
    for body in chain.bodies:
        assert all(isinstance(v, sp.Rational) for v in (body.mass, *body.com, *body.inertia))
    assert all(isinstance(v, sp.Rational) for v in (*chain.tool.rotation, *chain.tool.translation, chain.gravity))
    assert chain.gravity == sp.Rational(981, 100)
    assert load_urdf(path, **kwargs) == chain


def test_panda_chain():
    """The Panda with tip panda_hand and both fingers locked: 7 revolute joints, panda_link8, the hand, its tcp
    and the two fingers merged into the last body (mass 1.495522 = 0.73 + 2 * 0.015 + link7's 0.735522), the
    decimals exact as written (joint 1 at z = 0.333 = 333/1000), the tool frame the hand's (z 0.107, yaw -pi/4).
    Without lock, or without tip, the fingers are refused by name. A failure names the rule that changed."""
    path, kwargs = arm("panda")
    chain = load_urdf(path, **kwargs)
    assert (chain.name, chain.dof, chain.base, chain.tip) == ("panda", 7, "panda_link0", "panda_hand")
    assert chain.locked == PANDA_FINGERS
    assert chain.merged[-1] == ("panda_link8", "panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger")
    assert chain.bodies[-1].mass == sp.Rational(1495522, 10**6)
    assert chain.joints[0].origin.translation == (0, 0, sp.Rational(333, 1000))
    assert chain.joints[0].damping == sp.Rational(3, 1000) and chain.joints[0].upper == sp.Rational(28973, 10000)
    assert chain.tool.translation == (0, 0, sp.Rational(107, 1000))
    assert abs(float(chain.tool.rotation[0]) - np.cos(-np.pi / 4)) < 1e-16
    with pytest.raises(UrdfFileError, match=r"joint\[panda_finger_joint1\]: a prismatic joint off the chain"):
        load_urdf(path, tip="panda_hand")
    with pytest.raises(UrdfFileError, match=r"tip: .* 2 leaves \('panda_leftfinger', 'panda_rightfinger'\)"):
        load_urdf(path)
    assert load_urdf(path, lock=PANDA_FINGERS).tip == "panda_link7"  # the single leaf once the fingers are held


def test_ur5_default_tip_and_tool():
    """The UR5's single leaf of moving joints is wrist_3_link (ee_link and tool0, fixed to it, merged): the
    default tip, with an identity tool; tip="tool0" gives the same bodies and tool0's frame as the tool; and a
    `tool` offset composes after it (tip="tool0" with tool T equals tip=wrist_3_link with tool = tool0 * T).
    The UR5 writes pi/2 as 1.57079632679, whose double is not pi/2's: those rotations keep cos = 4.9e-12, as
    Pinocchio's do. A failure means the default tip or the tool composition changed."""
    path, _ = arm("ur5")
    chain = load_urdf(path)
    assert (chain.dof, chain.base, chain.tip, chain.merged[-1]) == (6, "world", "wrist_3_link", ("ee_link", "tool0"))
    assert chain.tool == Pose.identity()
    tool0 = load_urdf(path, tip="tool0")
    assert tool0.bodies == chain.bodies and tool0.joints == chain.joints
    offset = Pose(Pose.identity().rotation, (sp.Rational(1, 10), 0, sp.Rational(-1, 5)))
    assert load_urdf(path, tip="tool0", tool=offset).tool == tool0.tool.compose(offset)
    shoulder = chain.joints[1].origin.rotation  # rpy 0 1.57079632679 0
    exact = sp.cos(sp.Rational("1.57079632679")).evalf(60)
    assert shoulder[0] != 0 and abs(shoulder[0] - exact) < sp.Rational(1, 10**50)  # 40 digits of 4.9e-12


def test_rpy_convention_and_exact_quarter_turns():
    """rpy is R = Rz(yaw) Ry(pitch) Rx(roll) (Pinocchio's rpyToMatrix, to 1e-15); an angle whose double is the
    double of k pi/2 (|k| <= 4) has exact cos and sin in {0, +-1}, whatever its digits ("1.5707963267948966",
    "1.57079632679489661923"); any other angle has 40-digit rationals. A failure means rotations are built
    in another order, or a quarter turn is no longer exact (a 1e-17 entry where 0 belongs)."""
    pin = pytest.importorskip("pinocchio")
    for rpy in ((0.3, -0.7, 1.2), (np.pi / 2, 0.1, -np.pi), (-2.5, np.pi / 2, 0.4)):
        exact = rpy_rotation([Fraction(repr(a)) for a in rpy])
        np.testing.assert_allclose(np.array(exact, dtype=float).reshape(3, 3), pin.rpy.rpyToMatrix(*rpy), atol=1e-15)
    for text, k in (("1.5707963267948966", 1), ("1.57079632679489661923", 1), ("-3.141592653589793", 2)):
        assert cos_sin(Fraction(text)) == ((1, 0), (0, 1), (-1, 0))[k]
    assert cos_sin(Fraction("6.283185307179586")) == (1, 0) and cos_sin(Fraction("-4.71238898038469")) == (0, 1)
    c, s = cos_sin(Fraction("0.3"))
    assert c.denominator > 10**30 and abs(c - Fraction(str(sp.cos(sp.Rational(3, 10)).evalf(45)))) < Fraction(1, 10**40)
    assert abs(c * c + s * s - 1) < Fraction(1, 10**38)
    assert cos_sin(Fraction("1.57079632679"))[0] != 0


def test_mixed_chain_merging():
    """The hand-written chain: j2 prismatic along -z, j3 and j4 unaligned axes normalised exactly (sqrt(2)/2,
    3/5, 4/5), the fixed links mid and sensor merged into l2, l3_shell and the locked flap into l3 (whose own
    link has no <inertial>), hand and tcp into l4; the pedestal (fixed to the base) is ignored; mass of l2's
    body 1.5 + 0.5 + 0.2 exactly. A failure means a merge rule changed."""
    path, kwargs = arm("mixed4")
    chain = load_urdf(path, **kwargs)
    assert [j.kind for j in chain.joints] == [REVOLUTE, PRISMATIC, REVOLUTE, REVOLUTE]
    assert chain.joints[1].axis == (0, 0, -1)
    assert chain.joints[2].axis == (sp.sqrt(2) / 2, sp.sqrt(2) / 2, 0)
    assert chain.joints[3].axis == (sp.Rational(3, 5), 0, sp.Rational(4, 5))
    assert chain.merged == ((), ("mid", "sensor"), ("l3_shell", "flap"), ("hand", "tcp"))
    assert chain.bodies[1].mass == sp.Rational(22, 10) and chain.bodies[2].mass == sp.Rational(13, 10)
    assert chain.joints[3].lower is None and chain.joints[1].lower == sp.Rational(-1, 10)
    assert chain.joints[0].friction == sp.Rational(1, 10) and chain.joints[1].damping == 2


def test_planar3_urdf_matches_yaml():
    """robots/planar3.urdf is the report's arm: 3 revolute joints about -y (the planar +z), gravity 9.81 along
    -z (the planar -y); per link, mass and damping equal the YAML's exactly, and length, com and the inertia
    about the rotation axis (iyy; ixx = izz = iyy) equal the YAML's ratios 1/3, 1/6, 1/36 as the nearest
    doubles (written with 17 digits). A failure means the URDF no longer describes the YAML's arm."""
    robot = load_robot(ROOT / "robots" / "planar3.yaml")
    chain = load_urdf(ROOT / "robots" / "planar3.urdf", tip="tcp")
    assert chain.dof == robot.dof == 3 and chain.name == robot.name and chain.gravity == robot.gravity
    lengths = [j.origin.translation for j in chain.joints[1:]] + [chain.tool.translation]
    for link, joint, body, length in zip(robot.links, chain.joints, chain.bodies, lengths):
        assert joint.axis == (0, -1, 0) and joint.kind == REVOLUTE and joint.origin.rotation == Pose.identity().rotation
        assert body.mass == link.mass and joint.damping == link.damping
        assert float(length[0]) == float(link.length) and length[1:] == (0, 0)
        assert float(body.com[0]) == float(link.com) and body.com[1:] == (0, 0)
        xx, xy, xz, yy, yz, zz = body.inertia
        assert float(yy) == float(link.inertia) and xx == yy == zz and xy == xz == yz == 0
    assert chain.joints[0].origin == Pose.identity()


# --- refusals -------------------------------------------------------------------------------------------------

INERTIAL = '<inertial><origin xyz="0.1 0 0"/><mass value="{mass}"/><inertia {tensor}/></inertial>'
TENSOR = 'ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"'
LIMIT = '<limit lower="-2" upper="2" effort="10" velocity="2"/>'


def _joint(name, kind, parent, child, *, rpy="0 0 0", axis="1 0 0", extra="", limit=True) -> str:
    """One <joint>, with a valid <limit> when its type requires one (revolute, prismatic) and `limit`."""
    limits = LIMIT if limit and kind in ("revolute", "prismatic") else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.1" rpy="{rpy}"/><axis xyz="{axis}"/>{limits}{extra}</joint>'
    )


def _urdf(
    name="two",
    *,
    j1="revolute",
    j2="revolute",
    axis="0 0 1",
    rpy="0 0 0",
    mass2="1.5",
    tensor1=TENSOR,
    inertial2=True,
    extra1="",
    limit1=True,
    links="",
    joints="",
) -> str:
    """A valid 2-joint chain base -> l1 -> l2, with one part changed."""
    body = [
        f'<robot name="{name}">',
        '<link name="base"/>',
        f'<link name="l1">{INERTIAL.format(mass="2", tensor=tensor1)}</link>',
        f'<link name="l2">{INERTIAL.format(mass=mass2, tensor=TENSOR) if inertial2 else ""}</link>',
        links,
        _joint("j1", j1, "base", "l1", axis=axis, extra=extra1, limit=limit1),
        _joint("j2", j2, "l1", "l2", rpy=rpy, axis="0 1 0", extra=""),
        joints,
        "</robot>",
    ]
    return "\n".join(body)


FLAP = (
    '<link name="flap">' + INERTIAL.format(mass="0.1", tensor=TENSOR) + "</link>",
    _joint("flap", "revolute", "l1", "flap"),
)
BAD = {
    # id: (file text, load_urdf keyword arguments, field, words the problem must hold)
    "malformed XML": ('<robot name="x"><link name="a"></robot>', {}, "<file>", ["invalid XML at line 1, column"]),
    "entity declaration": (
        '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="x">&a;</robot>',
        {},
        "<file>",
        ["entity declaration 'a'", "not expanded"],
    ),
    "not a robot root": (
        '<model name="x"><link name="a"/></model>',
        {},
        "<file>",
        ["expected a <robot> root", "model"],
    ),
    "duplicate link": (_urdf(links='<link name="l1"/>'), {}, "link[l1]", ["given twice"]),
    "duplicate joint": (
        _urdf(
            links='<link name="l3"/>',
            joints=_joint("j2", "fixed", "l2", "l3"),
        ),
        {},
        "joint[j2]",
        ["given twice"],
    ),
    "unknown parent": (
        _urdf(joints=_joint("j3", "fixed", "nowhere", "l2")),
        {},
        "joint[j3].parent",
        ["unknown link 'nowhere'"],
    ),
    "two parents": (
        _urdf(joints=_joint("j3", "fixed", "base", "l2")),
        {},
        "joint[j3].child",
        ["already has parent joint 'j2'", "closed loops"],
    ),
    "cycle": (
        _urdf(
            links='<link name="a"/><link name="b"/>',
            joints=_joint("ab", "fixed", "a", "b") + _joint("ba", "fixed", "b", "a"),
        ),
        {},
        "joint[ba]",
        ["closes a cycle", "a -> b -> a"],
    ),
    "two roots": (_urdf(links='<link name="loose"/>'), {}, "robot", ["2 root links", "'loose'"]),
    "unknown joint type": (_urdf(j2="hinge"), {}, "joint[j2].type", ["unknown joint type 'hinge'"]),
    "floating joint on the chain": (_urdf(j2="floating"), {}, "joint[j2].type", ["floating joint on the chain"]),
    "planar joint off the chain, merged": (
        _urdf(links=FLAP[0], joints=FLAP[1].replace('type="revolute"', 'type="planar"')),
        {"tip": "l2"},
        "joint[flap].type",
        ["planar joint is not supported", "merged"],
    ),
    "moving joint off the chain without lock": (
        _urdf(links=FLAP[0], joints=FLAP[1]),
        {"tip": "l2"},
        "joint[flap]",
        ["off the chain base->l2", "lock=['flap']"],
    ),
    "lock not a list of names": (_urdf(), {"lock": 5}, "lock", ["expected a list of joint names"]),
    "unknown lock name": (_urdf(), {"lock": ["flop"]}, "lock", ["unknown joint 'flop'"]),
    "lock of a chain joint": (_urdf(), {"tip": "l2", "lock": ["j2"]}, "lock", ["'j2' is on the chain"]),
    "several leaves without tip": (
        _urdf(links=FLAP[0], joints=FLAP[1]),
        {},
        "tip",
        ["2 leaves ('l2', 'flap')", "pass tip="],
    ),
    "unknown tip": (_urdf(), {"tip": "l9"}, "tip", ["unknown link 'l9'"]),
    "tip not below base": (_urdf(), {"base": "l2", "tip": "l1"}, "tip", ["not below the base link 'l2'"]),
    "unknown base": (_urdf(), {"base": "b9"}, "base", ["unknown link 'b9'"]),
    "no moving joint to the tip": (_urdf(j1="fixed", j2="fixed"), {"tip": "l2"}, "tip", ["no moving joint"]),
    "zero axis": (_urdf(axis="0 0 0"), {}, "joint[j1].axis.xyz", ["is zero"]),
    "bad rpy count": (_urdf(rpy="0 1.57"), {}, "joint[j2].origin.rpy", ["expected 3 numbers, got 2"]),
    "non-number": (_urdf(mass2="1.5kg"), {}, "link[l2].inertial.mass", ["expected a decimal number", "'1.5kg'"]),
    "out of range": (_urdf(mass2="1e12"), {}, "link[l2].inertial.mass", ["'1e12': a magnitude above 1e9"]),
    "beyond double": (
        _urdf(extra1='<dynamics damping="1e-400"/>'),
        {},
        "joint[j1].dynamics.damping",
        ["magnitude in [1e-300, 1e300]"],
    ),
    "body mass below 1e-9": (_urdf(mass2="1e-12"), {}, "link[l2].inertial.mass", ["below 1e-9 kg"]),
    "negative link mass": (_urdf(mass2="-1"), {}, "link[l2].inertial.mass", ["must be >= 0"]),
    "mass 0 on a chain body": (_urdf(mass2="0"), {}, "link[l2].inertial.mass", ["has mass 0", "needs mass > 0"]),
    "missing inertial": (_urdf(inertial2=False), {}, "link[l2].inertial", ["missing", "mass 0"]),
    "missing inertia entry": (
        _urdf(tensor1='ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0"'),
        {},
        "link[l1].inertial.inertia.izz",
        ["missing"],
    ),
    "non-PSD inertia": (
        _urdf(tensor1='ixx="0.01" ixy="0.05" ixz="0" iyy="0.02" iyz="0" izz="0.02"'),
        {},
        "link[l1].inertial.inertia",
        ["not positive semi-definite", "xy 2 x 2 minor"],
    ),
    "triangle inequality violated": (
        _urdf(tensor1='ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.04"'),
        {},
        "link[l1].inertial.inertia",
        ["triangle inequality", "ixx + iyy >= izz fails"],
    ),
    "triangle inequality violated, rotated tensor": (
        _urdf(tensor1='ixx="0.015" ixy="0.005" ixz="0" iyy="0.015" iyz="0" izz="0.04"'),
        {},
        "link[l1].inertial.inertia",
        ["triangle inequality", "tr(I)/2 * 1 - I"],
    ),
    "lower > upper": (
        _urdf(extra1='<limit lower="1" upper="-1" effort="1" velocity="1"/>', limit1=False),
        {},
        "joint[j1].limit",
        ["lower 1 > upper -1"],
    ),
    "negative damping": (
        _urdf(extra1='<dynamics damping="-0.1"/>'),
        {},
        "joint[j1].dynamics.damping",
        ["must be >= 0"],
    ),
    "revolute joint without limit": (_urdf(limit1=False), {}, "joint[j1].limit", ["missing", "continuous"]),
    "limit without effort": (
        _urdf(extra1='<limit lower="-1" upper="1" velocity="1"/>', limit1=False),
        {},
        "joint[j1].limit.effort",
        ["missing"],
    ),
    "given twice": (_urdf(extra1='<axis xyz="1 0 0"/>'), {}, "joint[j1].axis", ["given 2 times"]),
    "bad name": (_urdf(name="3arm"), {}, "robot.name", ["valid C identifier", "pass name="]),
    "bad name argument": (_urdf(), {"name": "math"}, "name", ["would shadow 'math'"]),
    "negative gravity": (_urdf(), {"gravity": -9.81}, "gravity", ["must be >= 0"]),
    "tool not a Pose": (_urdf(), {"tool": (0, 0, 1)}, "tool", ["expected a Pose"]),
}


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_refused_in_one_line(tmp_path, case):
    """Each rule of docs/urdf_input.md refuses its bad file or argument with one line `FILE: FIELD: PROBLEM`,
    starting with the file's path, naming the field, and saying what is wrong (the words listed). A failure
    means the rule no longer holds, holds with another message, or a problem escapes as another exception."""
    text, kwargs, field, words = BAD[case]
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(UrdfFileError) as info:
        load_urdf(path, **kwargs)
    message = str(info.value)
    assert "\n" not in message and len(message) < 1000, message
    assert message.startswith(f"{path}: {field}: "), message
    for word in words:
        assert word in message, f"expected {word!r} in {message!r}"


def test_file_checks_are_shared(tmp_path):
    """The file checks are read_text's (armgen/yaml_input.py): a missing path, a directory and a non-UTF-8
    file are refused in one line on <file>. A failure means the reader bypasses the shared loader."""
    for path, words in (
        (tmp_path / "missing.urdf", "cannot read"),
        (tmp_path, "is a directory"),
    ):
        with pytest.raises(UrdfFileError, match=f"^{path}: <file>: {words}"):
            load_urdf(path)
    bad = tmp_path / "latin1.urdf"
    bad.write_bytes(b'<robot name="caf\xe9"/>')
    with pytest.raises(UrdfFileError, match="<file>: not UTF-8"):
        load_urdf(bad)


def test_the_valid_template_loads(tmp_path):
    """The template the refusals mutate is itself valid (so each refusal is due to its one change), and the
    example robot files all parse (xarm7's robot name UF_ROBOT is a valid C identifier)."""
    path = tmp_path / "robot.urdf"
    path.write_text(_urdf())
    chain = load_urdf(path)
    assert (chain.dof, chain.tip, chain.name) == (2, "l2", "two")
    assert load_urdf(example_robot("xarm_description/urdf/xarm7.urdf")).name == "UF_ROBOT"
