"""URDF reader: a spatial serial chain (derive/spatial/chain.py) from a URDF file, exact and validated.

The file is read by armgen.yaml_input.read_text (a regular file, at most 1 MiB, UTF-8, no control
characters) and parsed by the standard library's expat into an ElementTree; entity declarations are
refused, so nothing is expanded and nothing outside the file is read. Only <robot>, its <link>s
(<inertial>: <origin>, <mass>, <inertia>) and <joint>s (<parent>, <child>, <origin>, <axis>, <limit>,
<dynamics>) are read; visual, collision, material, transmission, gazebo and unknown elements are
ignored (meshes are never loaded).

Every number is exact: decimals through derive.robot.exact_decimal (the robot files' one parser; magnitudes
at most 1e9 as in robot files, limits up to 1e300, tiny non-zero values allowed: CAD exports write rounding
noise such as 1e-17), rotations from rpy with exact cos/sin for angles that are, as doubles, multiples
of pi/2 and 40-digit rationals otherwise, axes normalised exactly. Fixed joints (and joints the caller
locks at 0) are merged: their child links' inertia is moved, exactly, into the moving body they hang
from. Every rule is listed in docs/urdf_input.md; every problem is one line ``FILE: FIELD: PROBLEM``
through :class:`UrdfFileError`, and nothing is returned.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from xml.etree import ElementTree as ET
from xml.parsers import expat

import sympy as sp

from armgen.yaml_input import InputFileError, read_text, short_repr
from derive.robot import RobotFileError, _check_name, exact_decimal
from derive.spatial.chain import PRISMATIC, REVOLUTE, Chain, Inertial, Joint, Pose

MOVING = ("revolute", "continuous", "prismatic")
REFUSED = ("floating", "planar")
JOINT_TYPES = (*MOVING, "fixed", *REFUSED)
GRAVITY = Fraction(981, 100)
LARGEST = 10**9  # the largest magnitude of a length, mass, inertia, angle, damping or friction (robot files' bound)
SMALLEST_MASS = Fraction(1, 10**9)  # a moving body's mass after merging, at least (robot files' bound)
TRIG_DIGITS = 40  # cos and sin of an angle that is no multiple of pi/2: rationals of this many digits
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

Vec = tuple[Fraction, ...]  # 3
Mat = tuple[Fraction, ...]  # 3 x 3, row-major

_ZERO, _ONE = Fraction(0), Fraction(1)
_IDENTITY: Mat = (_ONE, _ZERO, _ZERO, _ZERO, _ONE, _ZERO, _ZERO, _ZERO, _ONE)
# The double nearest k*pi/2 for k = -4..4 (computed at 30 digits, then rounded once), and exact cos, sin.
_QUARTER_TURNS = {float((k * sp.pi / 2).evalf(30)): k for k in range(-4, 5)}
_QUARTER_COS_SIN = {0: (_ONE, _ZERO), 1: (_ZERO, _ONE), 2: (-_ONE, _ZERO), 3: (_ZERO, -_ONE)}


class UrdfFileError(InputFileError):
    """A URDF file (or an argument of load_urdf) is refused; the message is one line naming file and field."""


# --- exact geometry (Fractions: fast, and convertible to SymPy at the end) ------------------------------


def _matmul(a: Mat, b: Mat) -> Mat:
    return tuple(sum((a[3 * i + k] * b[3 * k + j] for k in range(3)), _ZERO) for i in range(3) for j in range(3))


def _matvec(a: Mat, v) -> Vec:
    return tuple(sum((a[3 * i + k] * v[k] for k in range(3)), _ZERO) for i in range(3))


def _transpose(a: Mat) -> Mat:
    return tuple(a[3 * j + i] for i in range(3) for j in range(3))


@dataclass(frozen=True)
class _Frame:
    """A rigid transform in Fractions: x_parent = rotation x_child + translation."""

    rotation: Mat = _IDENTITY
    translation: Vec = (_ZERO, _ZERO, _ZERO)

    def then(self, other: _Frame) -> _Frame:
        """self * other."""
        p = _matvec(self.rotation, other.translation)
        return _Frame(_matmul(self.rotation, other.rotation), tuple(a + b for a, b in zip(p, self.translation)))

    def pose(self) -> Pose:
        return Pose(tuple(_sym(x) for x in self.rotation), tuple(_sym(x) for x in self.translation))


def _sym(x: Fraction) -> sp.Rational:
    return sp.Rational(x.numerator, x.denominator)


_TRIG_CACHE: dict[Fraction, tuple[Fraction, Fraction]] = {}


def cos_sin(angle: Fraction) -> tuple[Fraction, Fraction]:
    """Exact (cos, sin) of an angle as written: {0, +-1} when its double is the double of k*pi/2
    (|k| <= 4), otherwise the 40-significant-digit decimals of the exact angle's cos and sin."""
    k = _QUARTER_TURNS.get(float(angle))
    if k is not None:
        return _QUARTER_COS_SIN[k % 4]
    if angle not in _TRIG_CACHE:
        a = sp.Rational(angle.numerator, angle.denominator)
        _TRIG_CACHE[angle] = (
            Fraction(str(sp.cos(a).evalf(TRIG_DIGITS))),
            Fraction(str(sp.sin(a).evalf(TRIG_DIGITS))),
        )
    return _TRIG_CACHE[angle]


def rpy_rotation(rpy) -> Mat:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll), exact."""
    (cr, sr), (cp, spi), (cy, sy) = (cos_sin(a) for a in rpy)
    return (
        cy * cp,
        cy * spi * sr - sy * cr,
        cy * spi * cr + sy * sr,
        sy * cp,
        sy * spi * sr + cy * cr,
        sy * spi * cr - cy * sr,
        -spi,
        cp * sr,
        cp * cr,
    )


# --- the file's raw content ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _RawInertial:
    mass: Fraction
    origin: _Frame
    inertia: tuple[Fraction, ...]  # ixx ixy ixz iyy iyz izz, in the inertial origin's axes


@dataclass(frozen=True)
class _RawLink:
    name: str
    inertial: _RawInertial | None


@dataclass
class _RawJoint:
    name: str
    type: str
    parent: str
    child: str
    origin: _Frame
    axis: Vec
    limit: dict[str, Fraction]
    damping: Fraction
    friction: Fraction


@dataclass
class _Tree:
    name: str | None
    links: dict[str, _RawLink]
    joints: dict[str, _RawJoint]
    parent_joint: dict[str, _RawJoint] = field(default_factory=dict)  # child link -> its joint
    children: dict[str, list[_RawJoint]] = field(default_factory=dict)  # link -> joints below it, in file order


class _Reader:
    """Reads the elements; every refusal names the file and the field."""

    def __init__(self, path):
        self.path = path

    def fail(self, where: str, problem: str):
        raise UrdfFileError(self.path, where, problem)

    def one(self, where: str, element, tag: str):
        found = element.findall(tag)
        if len(found) > 1:
            self.fail(f"{where}.{tag}", f"given {len(found)} times; at most once")
        return found[0] if found else None

    def numbers(self, where: str, text: str, count: int, largest: int | None = LARGEST) -> tuple[Fraction, ...]:
        """`count` exact decimals separated by whitespace; each of magnitude at most `largest` (None: double's)."""
        parts = text.split()
        if len(parts) != count:
            self.fail(where, f"expected {count} numbers, got {len(parts)} ({short_repr(text)})")
        values = tuple(exact_decimal(self.path, where, part, error=UrdfFileError, bounded=False) for part in parts)
        for part, value in zip(parts, values):
            if largest is not None and abs(value) > largest:
                self.fail(
                    where,
                    f"{short_repr(part)}: a magnitude above 1e9 (SI units); larger values overflow the float "
                    "build's products of up to four values (FLT_MAX 3.4e38)",
                )
        return values

    def number(
        self, where: str, element, key: str, default: Fraction | None = None, largest: int | None = LARGEST
    ) -> Fraction | None:
        text = element.get(key)
        if text is None:
            return default
        return self.numbers(f"{where}.{key}", text, 1, largest)[0]

    def required(self, where: str, element, key: str) -> Fraction:
        if element.get(key) is None:
            self.fail(f"{where}.{key}", "missing")
        return self.numbers(f"{where}.{key}", element.get(key), 1)[0]

    def origin(self, where: str, element) -> _Frame:
        origin = self.one(where, element, "origin")
        if origin is None:
            return _Frame()
        xyz = self.numbers(f"{where}.origin.xyz", origin.get("xyz", "0 0 0"), 3)
        rpy = self.numbers(f"{where}.origin.rpy", origin.get("rpy", "0 0 0"), 3)
        return _Frame(rpy_rotation(rpy), xyz)

    def name(self, where: str, element) -> str:
        text = element.get("name")
        if text is None:
            self.fail(f"{where}.name", "missing")
        if not text.strip():
            self.fail(f"{where}.name", "empty")
        return text

    def link(self, where: str, element) -> _RawLink:
        inertial = self.one(where, element, "inertial")
        if inertial is None:
            return _RawLink(element.get("name"), None)
        where = f"{where}.inertial"
        mass = self.one(where, inertial, "mass")
        if mass is None:
            self.fail(f"{where}.mass", "missing (an <inertial> needs <mass value=...>)")
        if mass.get("value") is None:
            self.fail(f"{where}.mass", "missing value= (<mass value=...>)")
        value = self.numbers(f"{where}.mass", mass.get("value"), 1)[0]
        if value < 0:
            self.fail(f"{where}.mass", f"must be >= 0, got {short_repr(mass.get('value'))}")
        tensor = self.one(where, inertial, "inertia")
        if tensor is None:
            self.fail(f"{where}.inertia", "missing (an <inertial> needs <inertia ixx= ... izz=>)")
        entries = tuple(self.required(f"{where}.inertia", tensor, key) for key in INERTIA_KEYS)
        return _RawLink(element.get("name"), _RawInertial(value, self.origin(where, inertial), entries))

    def joint(self, where: str, element, name: str) -> _RawJoint:
        kind = element.get("type")
        if kind is None:
            self.fail(f"{where}.type", f"missing (one of {', '.join(JOINT_TYPES)})")
        if kind not in JOINT_TYPES:
            self.fail(f"{where}.type", f"unknown joint type {short_repr(kind)} (one of {', '.join(JOINT_TYPES)})")
        ends = []
        for tag in ("parent", "child"):
            end = self.one(where, element, tag)
            if end is None or end.get("link") is None:
                self.fail(f"{where}.{tag}", f"missing (<{tag} link=...>)")
            ends.append(end.get("link"))
        axis_element = self.one(where, element, "axis")
        axis: Vec = (_ONE, _ZERO, _ZERO)
        if axis_element is not None and axis_element.get("xyz") is not None:
            axis = self.numbers(f"{where}.axis.xyz", axis_element.get("xyz"), 3)
        limit: dict[str, Fraction] = {}
        limit_element = self.one(where, element, "limit")
        if limit_element is None and kind in ("revolute", "prismatic"):
            self.fail(
                f"{where}.limit",
                f"missing: URDF requires <limit effort=... velocity=...> on a {kind} joint (urdfdom, which "
                "Pinocchio and ROS read URDF with, refuses the file); a revolute joint without limits is continuous",
            )
        if limit_element is not None and kind in MOVING:
            for key in ("effort", "velocity"):
                if limit_element.get(key) is None:
                    self.fail(f"{where}.limit.{key}", "missing: URDF requires effort and velocity in <limit>")
            for key in ("lower", "upper", "effort", "velocity"):
                value = self.number(f"{where}.limit", limit_element, key, largest=None)  # 1e16 may mean none
                if value is not None:
                    limit[key] = value
        dynamics = self.one(where, element, "dynamics")
        damping = friction = _ZERO
        if dynamics is not None:
            damping = self.number(f"{where}.dynamics", dynamics, "damping") or _ZERO
            friction = self.number(f"{where}.dynamics", dynamics, "friction") or _ZERO
        return _RawJoint(
            name,
            kind,
            ends[0],
            ends[1],
            self.origin(where, element),
            axis,
            limit,
            damping,
            friction,
        )


def _parse_xml(path, text: str) -> ET.Element:
    """The document's element tree by expat, refusing entity declarations (nothing is expanded)."""
    builder = ET.TreeBuilder()
    parser = expat.ParserCreate()

    def entity(name, *_):
        raise UrdfFileError(
            path,
            "<file>",
            f"entity declaration {short_repr(name)} at line {parser.CurrentLineNumber}: "
            "entities are not expanded (a URDF needs none)",
        )

    parser.EntityDeclHandler = entity
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        raise UrdfFileError(
            path, "<file>", f"invalid XML at line {exc.lineno}, column {exc.offset + 1}: {expat.ErrorString(exc.code)}"
        ) from None
    return builder.close()


def _read_tree(path, root: ET.Element) -> _Tree:
    r = _Reader(path)
    if root.tag != "robot":
        r.fail("<file>", f"expected a <robot> root element, got <{short_repr(root.tag, 40)[1:-1]}>")
    links: dict[str, _RawLink] = {}
    for i, element in enumerate(root.findall("link")):
        name = r.name(f"link#{i + 1}", element)
        if name in links:
            r.fail(f"link[{name}]", "given twice (link names must be unique)")
        links[name] = r.link(f"link[{name}]", element)
    if not links:
        r.fail("robot", "has no <link>")
    joints: dict[str, _RawJoint] = {}
    for i, element in enumerate(root.findall("joint")):
        name = r.name(f"joint#{i + 1}", element)
        if name in joints:
            r.fail(f"joint[{name}]", "given twice (joint names must be unique)")
        joints[name] = r.joint(f"joint[{name}]", element, name)
    tree = _Tree(root.get("name"), links, joints, {}, {name: [] for name in links})
    for joint in joints.values():
        where = f"joint[{joint.name}]"
        for tag, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                r.fail(f"{where}.{tag}", f"unknown link {short_repr(link)}")
        if joint.parent == joint.child:
            r.fail(where, f"closes a cycle: its parent and child are both link {short_repr(joint.child)}")
        if joint.child in tree.parent_joint:
            r.fail(
                f"{where}.child",
                f"link {short_repr(joint.child)} already has parent joint "
                f"{short_repr(tree.parent_joint[joint.child].name)}: a URDF is a tree (closed loops are not supported)",
            )
        tree.parent_joint[joint.child] = joint
        tree.children[joint.parent].append(joint)
    roots = [name for name in links if name not in tree.parent_joint]
    if len(roots) > 1:
        r.fail("robot", f"has {len(roots)} root links ({_listing(roots)}): a URDF is one tree with one root")
    reached = set(roots) | {link for root_link in roots for link in _below(tree, root_link)}
    for name in links:  # every link not reached has a cycle above it
        if name not in reached:
            seen, link = [], name
            while link not in seen:
                seen.append(link)
                link = tree.parent_joint[link].parent
            cycle = seen[seen.index(link) :]
            r.fail(
                f"joint[{tree.parent_joint[link].name}]",
                f"closes a cycle ({' -> '.join(reversed([*cycle, link]))}): a URDF is a tree",
            )
    return tree


def _below(tree: _Tree, link: str) -> list[str]:
    """The links below `link`, depth first in file order (iterative: no recursion limit)."""
    out, stack = [], [j.child for j in reversed(tree.children[link])]
    while stack:
        name = stack.pop()
        out.append(name)
        stack.extend(j.child for j in reversed(tree.children[name]))
    return out


def _listing(names, limit: int = 8) -> str:
    shown = ", ".join(short_repr(n, 40) for n in names[:limit])
    return shown + (f", ... ({len(names)} in all)" if len(names) > limit else "")


# --- exact inertia -------------------------------------------------------------------------------------------


def _tensor(entries) -> Mat:
    xx, xy, xz, yy, yz, zz = entries
    return (xx, xy, xz, xy, yy, yz, xz, yz, zz)


def _psd_failure(m: Mat) -> str | None:
    """None if the symmetric 3 x 3 `m` is positive semi-definite (every principal minor >= 0, exactly),
    else which principal minor is negative."""
    axes = "xyz"
    for i in range(3):
        if m[4 * i] < 0:
            return f"{axes[i]}{axes[i]} = {float(m[4 * i]):.6g}"
    for i, j in ((0, 1), (0, 2), (1, 2)):
        minor = m[4 * i] * m[4 * j] - m[3 * i + j] ** 2
        if minor < 0:
            return f"the {axes[i]}{axes[j]} 2 x 2 minor = {float(minor):.6g}"
    det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6])
    if det < 0:
        return f"the determinant = {float(det):.6g}"
    return None


def _check_inertia(path, where: str, entries) -> None:
    """Symmetric (by URDF's six entries) positive semi-definite, and the triangle inequalities: each principal
    moment <= the sum of the other two, exactly that Sigma = tr(I)/2 * 1 - I (the second moment of the mass
    about the com) is positive semi-definite. Both frame-independent, so checked as written."""
    tensor = _tensor(entries)
    why = _psd_failure(tensor)
    if why:
        raise UrdfFileError(
            path, where, f"not positive semi-definite ({why} < 0): a body's principal moments of inertia are >= 0"
        )
    half = (tensor[0] + tensor[4] + tensor[8]) / 2
    sigma = tuple((half if i % 4 == 0 else _ZERO) - x for i, x in enumerate(tensor))
    why = _psd_failure(sigma)
    if why:
        xx, xy, xz, yy, yz, zz = entries
        if xy == xz == yz == 0:
            a, b, c, names = next(
                case
                for case in (
                    (xx, yy, zz, "ixx + iyy >= izz"),
                    (xx, zz, yy, "ixx + izz >= iyy"),
                    (yy, zz, xx, "iyy + izz >= ixx"),
                )
                if case[0] + case[1] < case[2]
            )
            detail = f"{names} fails: {float(a):.6g} + {float(b):.6g} < {float(c):.6g}"
        else:
            detail = f"tr(I)/2 * 1 - I is not positive semi-definite: {why} < 0"
        raise UrdfFileError(
            path,
            where,
            f"violates the triangle inequality ({detail}): each principal moment of a real body is at most "
            "the sum of the other two",
        )


@dataclass
class _Mass:
    """Accumulated mass, first moment and inertia about the frame's origin (Fractions, in one frame)."""

    mass: Fraction = _ZERO
    moment: list[Fraction] = field(default_factory=lambda: [_ZERO, _ZERO, _ZERO])
    origin_inertia: list[Fraction] = field(default_factory=lambda: [_ZERO] * 9)

    def add(self, mass: Fraction, com: Vec, inertia: Mat) -> None:
        """A body of `mass` at `com` with `inertia` about its com, all in this frame (parallel axes)."""
        self.mass += mass
        square = sum((c * c for c in com), _ZERO)
        for i in range(3):
            self.moment[i] += mass * com[i]
            for j in range(3):
                self.origin_inertia[3 * i + j] += inertia[3 * i + j] + mass * (
                    (square if i == j else _ZERO) - com[i] * com[j]
                )

    def about_com(self) -> tuple[Vec, Mat]:
        com = tuple(m / self.mass for m in self.moment)
        square = sum((c * c for c in com), _ZERO)
        inertia = tuple(
            self.origin_inertia[3 * i + j] - self.mass * ((square if i == j else _ZERO) - com[i] * com[j])
            for i in range(3)
            for j in range(3)
        )
        return com, inertia


# --- the chain -----------------------------------------------------------------------------------------------


def _axis(path, joint: _RawJoint) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    where = f"joint[{joint.name}].axis.xyz"
    square = sum((a * a for a in joint.axis), _ZERO)
    if square == 0:
        raise UrdfFileError(path, where, f"is zero: a {joint.type} joint needs a direction")
    nonzero = [a for a in joint.axis if a != 0]
    if len(nonzero) == 1:  # a coordinate axis stays integer
        return tuple(sp.Integer((a > 0) - (a < 0)) for a in joint.axis)
    norm = sp.sqrt(_sym(square))
    return tuple(_sym(a) / norm for a in joint.axis)


def _exact_argument(path, where: str, value) -> Fraction:
    if isinstance(value, bool):
        raise UrdfFileError(path, where, f"expected a number, got {short_repr(value)}")
    if isinstance(value, (int, Fraction)):
        return Fraction(value)
    if isinstance(value, sp.Rational):
        return Fraction(int(value.p), int(value.q))
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise UrdfFileError(path, where, f"must be finite, got {value!r}")
        return Fraction(repr(value))
    if isinstance(value, str):
        return exact_decimal(path, where, value, error=UrdfFileError)
    raise UrdfFileError(path, where, f"expected a number, got {type(value).__name__} {short_repr(value)}")


def _chain_name(path, name, robot_name) -> str:
    given = name is not None
    value = name if given else robot_name
    if value is None:
        raise UrdfFileError(path, "robot.name", "missing: give <robot name=...> or pass name= to load_urdf")
    try:
        return _check_name(path, value)
    except RobotFileError as exc:
        if given:
            raise UrdfFileError(path, "name", exc.problem) from None
        raise UrdfFileError(
            path, "robot.name", f"{exc.problem} (it names the generated code: pass name= to load_urdf to choose one)"
        ) from None


def load_urdf(
    path,
    *,
    tip: str | None = None,
    base: str | None = None,
    tool: Pose | None = None,
    lock=(),
    gravity=None,
    name: str | None = None,
) -> Chain:
    """Read a URDF file and return the serial chain from `base` (default: the root link) to `tip` (default: the
    single leaf of the tree of moving joints below base), validated and exact.

    Fixed joints on and off the chain are merged into the moving body they hang from; a moving joint off the
    chain must be named in `lock` (held at q = 0, then merged like a fixed one). `tip` may name a link fixed to
    the last moving body: its frame then becomes the tool frame, composed with `tool` (a Pose in that link's
    frame, default identity). `gravity` (m/s^2, default 9.81) acts along -z of the base frame. `name` (default:
    the robot's name) prefixes the generated code. Raises UrdfFileError with one line.
    """
    text = read_text(path, UrdfFileError)
    tree = _read_tree(path, _parse_xml(path, text))
    links, joints = tree.links, tree.joints
    chain_name = _chain_name(path, name, tree.name)

    if gravity is None:
        g = GRAVITY
    else:
        g = _exact_argument(path, "gravity", gravity)
        if g < 0:
            raise UrdfFileError(path, "gravity", f"must be >= 0 (it acts along -z of the base frame), got {gravity!r}")
    if tool is not None and not (isinstance(tool, Pose) and len(tool.rotation) == 9 and len(tool.translation) == 3):
        raise UrdfFileError(path, "tool", f"expected a Pose (3 x 3 rotation, 3 translation), got {short_repr(tool)}")

    for where, value in (("base", base), ("tip", tip)):
        if value is not None and not isinstance(value, str):
            raise UrdfFileError(path, where, f"expected a link name, got {short_repr(value)}")
    if isinstance(lock, str):
        lock = (lock,)
    if not isinstance(lock, (list, tuple, set, frozenset)) or not all(isinstance(e, str) for e in lock):
        raise UrdfFileError(path, "lock", f"expected a list of joint names, got {short_repr(lock)}")
    root = next(n for n in links if n not in tree.parent_joint)
    base = root if base is None else base
    if base not in links:
        raise UrdfFileError(path, "base", f"unknown link {short_repr(base)}")
    below_base = _below(tree, base)
    below_set = set(below_base)

    locked: list[str] = []
    for entry in lock:
        if entry not in joints:
            raise UrdfFileError(path, "lock", f"unknown joint {short_repr(entry)}")
        joint = joints[entry]
        if joint.type == "fixed":
            raise UrdfFileError(path, "lock", f"joint {short_repr(entry)} is fixed already; nothing to lock")
        if joint.type in REFUSED:
            raise UrdfFileError(
                path,
                "lock",
                f"joint {short_repr(entry)} is {joint.type}; only a revolute, "
                "continuous or prismatic joint can be held at 0",
            )
        if joint.child not in below_set:
            raise UrdfFileError(
                path,
                "lock",
                f"joint {short_repr(entry)} is not below the base link {short_repr(base)}, so not part of the model",
            )
        if entry not in locked:
            locked.append(entry)

    def fixed_like(joint: _RawJoint) -> bool:
        return joint.type == "fixed" or joint.name in locked

    def group_root(link: str) -> str:
        """The moving link (or base) whose body `link` belongs to."""
        while link != base and fixed_like(tree.parent_joint[link]):
            link = tree.parent_joint[link].parent
        return link

    if tip is None:
        moving = [n for n in below_base if not fixed_like(tree.parent_joint[n])]  # each moving joint's child
        with_moving_child = {group_root(tree.parent_joint[n].parent) for n in moving}
        leaves = [n for n in moving if n not in with_moving_child]
        if not leaves:
            raise UrdfFileError(path, "tip", f"no moving joint below the base link {short_repr(base)}")
        if len(leaves) > 1:
            raise UrdfFileError(
                path,
                "tip",
                f"the tree of moving joints below {short_repr(base)} has {len(leaves)} leaves ({_listing(leaves)}): "
                "pass tip= to choose one (and lock= for the moving joints off that chain)",
            )
        tip = leaves[0]
    elif tip not in links:
        raise UrdfFileError(path, "tip", f"unknown link {short_repr(tip)}")
    elif tip not in below_set:
        raise UrdfFileError(path, "tip", f"link {short_repr(tip)} is not below the base link {short_repr(base)}")

    path_joints: list[_RawJoint] = []
    link = tip
    while link != base:
        path_joints.append(tree.parent_joint[link])
        link = tree.parent_joint[link].parent
    path_joints.reverse()
    on_path = {j.name for j in path_joints}
    for joint in path_joints:
        if joint.type in REFUSED:
            raise UrdfFileError(
                path,
                f"joint[{joint.name}].type",
                f"a {joint.type} joint on the chain {base}->{tip} is not supported (revolute, continuous, "
                "prismatic and fixed only)",
            )
        if joint.name in locked:
            raise UrdfFileError(
                path, "lock", f"joint {short_repr(joint.name)} is on the chain {base}->{tip}; lock only joints off it"
            )
    chain = [j for j in path_joints if j.type in MOVING]
    if not chain:
        raise UrdfFileError(path, "tip", f"no moving joint between {short_repr(base)} and {short_repr(tip)}")
    for n in below_base:  # top-down: the first offending joint is named
        joint = tree.parent_joint[n]
        if joint.name in on_path or joint.type == "fixed":
            continue
        if joint.type in REFUSED:
            raise UrdfFileError(
                path,
                f"joint[{joint.name}].type",
                f"a {joint.type} joint is not supported, and this one hangs below the base link {short_repr(base)} "
                "off the chain, whose subtrees are merged",
            )
        if joint.name not in locked:
            raise UrdfFileError(
                path,
                f"joint[{joint.name}]",
                f"a {joint.type} joint off the chain {base}->{tip}; pass lock=[{joint.name!r}] to hold it at 0 "
                "and merge its subtree (or choose another tip)",
            )

    # Each body: the moving link and every link fixed (or locked) below it, with its frame in the body's.
    members: dict[str, list[tuple[str, _Frame]]] = {base: [(base, _Frame())]}
    for n in below_base:  # parents come before children
        joint = tree.parent_joint[n]
        if fixed_like(joint):
            owner = group_root(joint.parent)
            frame = dict(members[owner])[joint.parent].then(joint.origin)
            members[owner].append((n, frame))
        else:
            members[n] = [(n, _Frame())]

    out_joints, out_bodies, merged = [], [], []
    previous = base
    for joint in chain:
        where = f"joint[{joint.name}]"
        parent_frame = dict(members[previous])[joint.parent]
        origin = parent_frame.then(joint.origin)
        limit = joint.limit
        if joint.type == "continuous":
            limit = {k: v for k, v in limit.items() if k not in ("lower", "upper")}
        if "lower" in limit and "upper" in limit and limit["lower"] > limit["upper"]:
            raise UrdfFileError(
                path, f"{where}.limit", f"lower {float(limit['lower']):g} > upper {float(limit['upper']):g}"
            )
        for key in ("effort", "velocity"):
            if key in limit and limit[key] < 0:
                raise UrdfFileError(path, f"{where}.limit.{key}", f"must be >= 0, got {float(limit[key]):g}")
        for key, amount in (("damping", joint.damping), ("friction", joint.friction)):
            if amount < 0:
                raise UrdfFileError(path, f"{where}.dynamics.{key}", f"must be >= 0, got {float(amount):g}")
        out_joints.append(
            Joint(
                name=joint.name,
                kind=PRISMATIC if joint.type == "prismatic" else REVOLUTE,
                origin=origin.pose(),
                axis=_axis(path, joint),
                damping=_sym(joint.damping),
                friction=_sym(joint.friction),
                **{k: _sym(v) for k, v in limit.items()},
            )
        )
        body = joint.child
        accumulated, any_inertial = _Mass(), False
        for member, frame in members[body]:
            inertial = links[member].inertial
            if inertial is None:
                continue
            any_inertial = True
            _check_inertia(path, f"link[{member}].inertial.inertia", inertial.inertia)
            to_body = frame.then(inertial.origin)
            rotation = to_body.rotation
            inertia = _matmul(_matmul(rotation, _tensor(inertial.inertia)), _transpose(rotation))
            accumulated.add(inertial.mass, to_body.translation, inertia)
        fixed_links = [m for m, _ in members[body][1:]]
        if not any_inertial:
            also = f" or on the links fixed to it ({_listing(fixed_links)})" if fixed_links else ""
            raise UrdfFileError(
                path,
                f"link[{body}].inertial",
                f"missing: no <inertial> on this moving link{also}; URDF's default would be mass 0",
            )
        if 0 < accumulated.mass < SMALLEST_MASS:
            raise UrdfFileError(
                path,
                f"link[{body}].inertial.mass",
                f"the body moved by joint {short_repr(joint.name)} has mass {float(accumulated.mass):g}, below 1e-9 "
                "kg (robot files' bound: m l^2 g must stay a normal number in the float build)",
            )
        if accumulated.mass <= 0:
            also = f" with the links fixed to it ({_listing(fixed_links)})" if fixed_links else ""
            raise UrdfFileError(
                path,
                f"link[{body}].inertial.mass",
                f"the body moved by joint {short_repr(joint.name)} has mass 0{also}; a moving body needs mass > 0",
            )
        com, inertia = accumulated.about_com()
        out_bodies.append(
            Inertial(
                mass=_sym(accumulated.mass),
                com=tuple(_sym(c) for c in com),
                inertia=tuple(_sym(inertia[k]) for k in (0, 1, 2, 4, 5, 8)),
            )
        )
        merged.append(tuple(fixed_links))
        previous = body

    tip_frame = dict(members[previous])[tip].pose()
    return Chain(
        name=chain_name,
        source=str(path),
        base=base,
        tip=tip,
        joints=tuple(out_joints),
        bodies=tuple(out_bodies),
        tool=tip_frame if tool is None else tip_frame.compose(tool),
        gravity=_sym(g),
        links=tuple(j.child for j in chain),
        merged=tuple(merged),
        locked=tuple(locked),
    )


__all__ = ["UrdfFileError", "cos_sin", "load_urdf", "rpy_rotation"]
