"""Scenario file: load and validate one simulation run described in YAML.

A scenario holds every number of a run (robot file, duration, step, start
state, controller and gains, targets, wall, noise, observer gain). Only the
fields a run uses are needed: a free fall is ``robot``, ``duration``, ``dt``,
``q0_deg``. Every problem is one line ``FILE: FIELD: PROBLEM`` through
:class:`ScenarioError`; validation never touches the generated code, so a bad
file is rejected before anything runs or is written.

The file is read by the shared loader armgen.yaml_input (the robot file's
limits and YAML 1.2 numbers: ``dt: 1e-3`` is a number); docs/input_rules.md
lists every rule. Gains are given as a scalar (k I), a list (diagonal) or a
list of rows (full matrix). Which controllers a robot has, and which inputs
each takes, is its manifest's controller table (api/<robot>.json, found by
sim.api; the only part of validation that reads generated output, and only
for a file with a controller); how a file gives each input is this module's
(INPUT_KEYS). A controller's ``eps`` and ``lam`` default to the generated
functions' defaults (the manifest's regularisers). Design-time values that
need the model (K_d from the square-root design, x_d = FK(q_d)) stay symbolic
here as :class:`DampingDesign` or ``x_d=None`` with ``q_d`` set, and are
resolved by ``sim.gains``.

``robot`` is a planar robot file (a path) or a spatial arm read from a URDF,
a mapping ``{urdf: PATH, tip: LINK, base: LINK, lock: [JOINT, ...], name: NAME,
gravity: G}`` of derive.urdf.load_urdf's arguments (only ``urdf`` required;
PATH relative to the scenario, or ``example-robot-data:REL`` for REL under the
installed example-robot-data's robots/). A spatial arm's Cartesian target is
``x_d: [x, y, z]`` with ``R_d: [[...], [...], [...]]`` (a rotation, rows), or
a joint target (x_d, R_d = FK(q_d)); its K and D are 6 x 6 on [position;
orientation]; it has no wall.
"""

from __future__ import annotations

import math
import sysconfig
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armgen.yaml_input import FieldReader, InputFileError, field_name, kind, load_yaml, short_repr
from derive.codegen.spec import EPS_AVOIDANCE_DEFAULT, LAM_DEFAULT
from derive.robot import Robot, RobotFileError, load_robot
from derive.spatial.chain import Chain
from derive.urdf import load_urdf

from . import api as manifest

DEFAULT_DT = 1e-3
DEFAULT_OUTPUT_EVERY = 1e-2
MAX_STEPS = 5_000_000  # 5e6 steps x ~40 doubles of record = 1.6 GB: the practical ceiling
# The step: at least 1 ns (a subnormal dt such as 5e-324 carries one bit and makes
# duration / dt overflow), at most 1 s (a step longer than any motion of an arm).
DT_RANGE = (1e-9, 1.0)
# Angles (q0, q_d, rad) and speeds (dq0, rad/s) within 1e3: there doubles are spaced
# 1.1e-13, so a step dt dq still moves the joint (at q = 1e300 nothing does: a
# silently frozen joint), and 1e3 rad/s (~10^4 rpm) is beyond any arm. A noise
# channel's standard deviation sqrt(power / sample_time) obeys the same bound.
MAX_ANGLE = 1e3
MAX_SPEED = 1e3
MAX_PATH = 4096  # PATH_MAX on Linux

# How a scenario file gives each controller input the simulator knows, by the
# input's name in the spec; a robot's manifest says which inputs each of its
# controllers takes, so a new law with these inputs needs no edit here.
STATE_INPUTS = ("q", "dq")  # the measurement: nothing to give
TARGET_INPUTS = ("q_d", "x_d", "R_d")  # q_d / q_d_deg; x_d (and R_d), or a joint target (x_d, R_d = FK(q_d))
GAIN_INPUTS = ("K_p", "K_d", "K", "D", "D_null")  # required gains (K_d: also a damping design)
NUMBER_INPUTS = ("k_s", "m_threshold", "eps", "lam")  # optional, >= 0; default 0 or the law's regulariser default
INPUT_KEYS = {"b": "friction"}  # optional; default the plant's joint_damping


def controller_keys(controller: manifest.Controller) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(required keys, optional keys) of a controller's mapping besides type and its target."""
    required = tuple(a for a in controller.inputs if a in GAIN_INPUTS)
    optional = tuple(a for a in controller.inputs if a in NUMBER_INPUTS) + tuple(
        INPUT_KEYS[a] for a in controller.inputs if a in INPUT_KEYS
    )
    return required, optional


# Every controller of the manifests read so far (the spec names a law the same for every robot).
_SEEN: dict[str, manifest.Controller] = {}


def _remember(table: dict[str, manifest.Controller]) -> dict[str, manifest.Controller]:
    _SEEN.update(table)
    return table


def _seen() -> dict[str, manifest.Controller]:
    if not _SEEN:  # the report's arm's, before any scenario was read
        for path in sorted((manifest.GENERATED / "api").glob("*.json")):
            try:
                _remember(manifest.read(manifest.GENERATED, path.stem).controllers)
            except manifest.GeneratedCodeError:
                pass
    return _SEEN


class _KnownControllers(Mapping):
    """Controller name -> (required keys, optional keys), over the controllers known so far."""

    def __getitem__(self, name: str):
        return controller_keys(_seen()[name])

    def __iter__(self) -> Iterator[str]:
        return iter(_seen())

    def __len__(self) -> int:
        return len(_seen())


class _ControllersTaking:
    """The known controllers that take input `name` (a law with a joint target q_d, a TCP target x_d)."""

    def __init__(self, name: str):
        self.name = name

    def __contains__(self, controller) -> bool:
        c = _seen().get(controller)
        return c is not None and self.name in c.inputs

    def __iter__(self) -> Iterator[str]:
        return iter([c for c in _seen() if c in self])


CONTROLLERS: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = _KnownControllers()
JOINT_TARGET_CONTROLLERS = _ControllersTaking("q_d")
CARTESIAN_CONTROLLERS = _ControllersTaking("x_d")
DAMPING_DESIGNS = ("sqrt_damping", "symmetric_damping")
FIGURE_PANELS = ("joints", "torques", "tcp_pose", "tcp_velocity", "tcp_path", "observer", "manipulability")

TOP_KEYS = (
    "task",
    "title",
    "robot",
    "duration",
    "dt",
    "q0",
    "q0_deg",
    "dq0",
    "dq0_deg",
    "joint_damping",
    "controller",
    "observer",
    "wall",
    "noise",
    "output_every",
    "figures",
    "report",
)


# A spatial arm's robot mapping: derive.urdf.load_urdf's arguments (docs/urdf_input.md).
URDF_KEYS = ("urdf", "tip", "base", "lock", "name", "gravity")
# `urdf: example-robot-data:REL` names REL under the installed example-robot-data wheel's robots/.
EXAMPLE_ROBOT_DATA = "example-robot-data:"
EXAMPLE_ROBOTS = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
ROTATION_TOLERANCE = 1e-9  # |R_d R_d^T - I| and |det R_d - 1|: a rotation written to ~10 digits passes


class ScenarioError(InputFileError):
    """A scenario file is malformed; the message is one line naming file and field."""


@dataclass(frozen=True)
class DampingDesign:
    """K_d designed at q0 from M(q0): 'sqrt_damping' (Problem 2.2.3) or 'symmetric_damping'."""

    method: str
    zeta: float


@dataclass(frozen=True)
class Controller:
    type: str
    q_d: np.ndarray | None = None  # joint target (rad); for Cartesian laws x_d = FK(q_d)
    x_d: np.ndarray | None = None  # TCP target [x, y] (m); spatial arms: the tool position [x, y, z]
    R_d: np.ndarray | None = None  # spatial arms: the tool's target orientation (3 x 3)
    K_p: np.ndarray | None = None
    K_d: np.ndarray | DampingDesign | None = None
    K: np.ndarray | None = None
    D: np.ndarray | None = None
    D_null: np.ndarray | None = None
    k_s: float = 0.0
    m_threshold: float = 0.0
    eps: float = EPS_AVOIDANCE_DEFAULT  # the generated laws' defaults (derive/codegen/spec.py); a parsed
    lam: float = LAM_DEFAULT  # controller takes its law's from the manifest
    friction: np.ndarray | None = None  # operational_space_control's b (None: the plant's joint damping)


@dataclass(frozen=True)
class Wall:
    """Half-plane {x : (x - point) . normal >= 0} is free space; normal is unit length."""

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float


@dataclass(frozen=True)
class NoiseChannel:
    power: np.ndarray  # per joint, Simulink "noise power" (PSD height)
    sample_time: float


@dataclass(frozen=True)
class Noise:
    seed: int
    q: NoiseChannel | None
    dq: NoiseChannel | None


@dataclass(frozen=True)
class Scenario:
    path: Path
    robot: Robot | Chain  # a planar robot file's, or a spatial chain read from a URDF
    robot_path: Path
    duration: float
    dt: float
    n_steps: int
    q0: np.ndarray
    dq0: np.ndarray
    joint_damping: np.ndarray
    controller: Controller
    observer_gain: np.ndarray | None
    wall: Wall | None
    noise: Noise | None
    output_every: int  # record stride in steps for CSV and figures
    task: int | None = None
    title: str = ""
    figures: tuple[str, ...] = ()
    report: dict = field(default_factory=dict)
    generated: Path | None = None  # the folder of the robot's generated code, if given (sim.api)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def dof(self) -> int:
        return self.robot.dof

    @property
    def spatial(self) -> bool:
        return isinstance(self.robot, Chain)


class _Reader(FieldReader):
    """Typed field access that raises ScenarioError naming the field."""

    error = ScenarioError

    def mapping(self, where: str, value, keys: tuple[str, ...]) -> dict:
        if not isinstance(value, dict):
            self.fail(where or "<file>", f"expected a mapping, got {_kind(value)}")
        prefix = f"{where}." if where else ""
        for key in value:
            if key not in keys:
                self.fail(f"{prefix}{field_name(key)}", f"unknown key (expected one of {', '.join(keys)})")
        return value

    def vector(self, where: str, value, n: int, *, minimum=None, bound=None, why="") -> np.ndarray:
        """n finite numbers; with `bound`, each of magnitude <= bound."""
        if not isinstance(value, list):
            self.fail(where, f"expected a list of {n} numbers, got {_kind(value)}")
        if len(value) != n:
            self.fail(where, f"expected {n} numbers, got {len(value)}")
        out = np.array([self.number(f"{where}[{i}]", v, minimum=minimum) for i, v in enumerate(value)])
        if bound is not None:
            for i, x in enumerate(out):
                if abs(x) > bound:
                    self.fail(f"{where}[{i}]", f"|{short_repr(value[i])}| exceeds {why}")
        return out

    def gain(self, where: str, value, n: int) -> np.ndarray:
        """Scalar -> k I, list of n -> diag, list of n rows of n -> full; positive semidefinite."""
        if isinstance(value, list) and value and all(isinstance(row, list) for row in value):
            if len(value) != n:
                self.fail(where, f"expected {n} rows, got {len(value)}")
            mat = np.array([self.vector(f"{where}[{i}]", row, n) for i, row in enumerate(value)])
        elif isinstance(value, list):
            mat = np.diag(self.vector(where, value, n))
        else:
            mat = self.number(where, value) * np.eye(n)
        sym = (mat + mat.T) / 2
        scale = float(np.max(np.abs(sym)))
        if not math.isfinite(scale) or scale > 1e150:
            # Beyond it the eigenvalues (and J^T K J in the law) overflow double.
            self.fail(
                where,
                f"entries of magnitude up to {scale:g} are beyond 1e150, where the law's products overflow double",
            )
        if np.min(np.linalg.eigvalsh(sym)) < -1e-12 * max(1.0, scale):
            self.fail(where, "must be positive semidefinite (a gain that pumps energy in)")
        return mat

    def angles(
        self, data: dict, where: str, key: str, n: int, required: bool, default=None, bound=MAX_ANGLE, unit="rad"
    ):
        """`key` in radians or `key_deg` in degrees, exactly one of them; |value| <= bound (in rad or rad/s)."""
        rad, deg = key in data, f"{key}_deg" in data
        prefix = f"{where}." if where else ""
        if rad and deg:
            self.fail(f"{prefix}{key}", f"give {key} (rad) or {key}_deg (degrees), not both")
        why = f"{bound:g} {unit} ({math.degrees(bound):.0f} degrees{'/s' if unit != 'rad' else ''}): beyond it " + (
            "a step dt dq no longer moves the joint in double and sin/cos lose their meaning"
            if unit == "rad"
            else "a step turns a joint by radians, which the integration cannot resolve"
        )
        if rad:
            return self.vector(f"{prefix}{key}", data[key], n, bound=bound, why=why)
        if deg:
            return np.radians(
                self.vector(f"{prefix}{key}_deg", data[f"{key}_deg"], n, bound=math.degrees(bound), why=why)
            )
        if required:
            self.fail(f"{prefix}{key}_deg", f"missing (give {key}_deg in degrees or {key} in radians)")
        return default


def _kind(value) -> str:
    return kind(value)


def _steps(r: _Reader, where: str, span: float, dt: float, what: str) -> int:
    ratio = span / dt
    if not math.isfinite(ratio) or ratio > MAX_STEPS:
        r.fail(
            where,
            f"{span:g} s is {ratio:g} steps of dt={dt:g}, more than the limit of {MAX_STEPS} "
            "(raise dt or shorten the span)",
        )
    k = round(ratio)
    if k < 1 or abs(k * dt - span) > 1e-9 * max(span, dt):
        r.fail(where, f"must be a whole number of steps dt={dt:g}, got {span:g} ({span / dt:g} steps) {what}")
    return k


def _controller(r: _Reader, raw, n: int, table) -> Controller:
    """The controller mapping; table() gives the robot's controller table (read only when needed)."""
    if raw is None:
        return Controller(type="none")
    if not isinstance(raw, dict):
        r.fail("controller", f"expected a mapping with a 'type', got {_kind(raw)}")
    ctype = raw.get("type")
    if ctype == "none":
        r.mapping("controller", raw, ("type",))
        return Controller(type="none")
    controllers = table() if isinstance(ctype, str) else {}
    if not isinstance(ctype, str) or ctype not in controllers:
        r.fail("controller.type", f"expected one of {', '.join(controllers or _seen())}, got {short_repr(ctype)}")
    law = controllers[ctype]
    unknown = [
        a
        for a in law.inputs
        if a not in STATE_INPUTS + TARGET_INPUTS + GAIN_INPUTS + NUMBER_INPUTS and a not in INPUT_KEYS
    ]
    if unknown:
        r.fail("controller.type", f"{ctype} takes the input {unknown[0]}, which a scenario file has no key for")
    required, optional = controller_keys(law)
    targets: tuple[str, ...] = ()
    if "q_d" in law.inputs:
        targets = ("q_d", "q_d_deg")
    elif "x_d" in law.inputs:
        targets = ("x_d",) + (("R_d",) if "R_d" in law.inputs else ()) + ("q_d", "q_d_deg")
    r.mapping("controller", raw, ("type",) + targets + required + optional)
    for key in required:
        if key not in raw:
            r.fail(f"controller.{key}", f"missing (required by {ctype})")
    kw: dict = {"type": ctype}
    if "q_d" in law.inputs:
        kw["q_d"] = r.angles(raw, "controller", "q_d", n, required=True)
    elif "x_d" in law.inputs:
        q_d = r.angles(raw, "controller", "q_d", n, required=False)
        if ("x_d" in raw) == (q_d is not None):
            r.fail(
                "controller.x_d",
                "give exactly one of x_d [x, y, z] with R_d or a joint target q_d / q_d_deg (x_d, R_d = FK(q_d))"
                if "R_d" in law.inputs
                else "give exactly one of x_d [x, y] or a joint target q_d / q_d_deg (x_d = FK(q_d))",
            )
        kw["q_d"] = q_d
        kw["x_d"] = r.vector("controller.x_d", raw["x_d"], law.input("x_d")["size"]) if "x_d" in raw else None
        if "R_d" in law.inputs:
            if ("R_d" in raw) != ("x_d" in raw):
                r.fail(
                    "controller.R_d",
                    "give x_d [x, y, z] together with R_d (3 rows of 3), or a joint target q_d / q_d_deg alone",
                )
            kw["R_d"] = _rotation(r, "controller.R_d", raw["R_d"]) if "R_d" in raw else None
    for key in law.inputs:
        if key == "K_d":
            kw[key] = _damping(r, raw[key], n)
        elif key in GAIN_INPUTS:
            kw[key] = r.gain(f"controller.{key}", raw[key], law.input(key)["shape"][0])
        elif key in NUMBER_INPUTS:
            default = law.default(key)
            kw[key] = (
                r.number(f"controller.{key}", raw[key], minimum=0.0)
                if key in raw
                else 0.0
                if default is None
                else float(default)
            )
    if kw.get("k_s", 0.0) > 0 and kw.get("m_threshold", 0.0) <= 0:
        r.fail("controller.m_threshold", "must be > 0 when k_s > 0 (the avoidance is active below it)")
    if kw.get("k_s", 0.0) > 0 and kw.get("eps", EPS_AVOIDANCE_DEFAULT) <= 0:
        r.fail("controller.eps", "must be > 0 when k_s > 0 (it keeps the torque finite at m = 0)")
    for key, name in INPUT_KEYS.items():
        if key in law.inputs and name in raw:
            kw[name] = r.vector(f"controller.{name}", raw[name], law.input(key)["size"], minimum=0.0)
    return Controller(**kw)


def _rotation(r: _Reader, where: str, raw) -> np.ndarray:
    """3 rows of 3 numbers forming a rotation: orthonormal with det +1, to ROTATION_TOLERANCE."""
    if not isinstance(raw, list) or len(raw) != 3 or not all(isinstance(row, list) for row in raw):
        r.fail(where, f"expected a rotation matrix, 3 rows of 3 numbers, got {short_repr(raw)}")
    mat = np.array([r.vector(f"{where}[{i}]", row, 3) for i, row in enumerate(raw)])
    off = float(np.max(np.abs(mat @ mat.T - np.eye(3))))
    if off > ROTATION_TOLERANCE:
        r.fail(where, f"is not orthonormal: max |R_d R_d^T - I| = {off:.3g} > {ROTATION_TOLERANCE:g}")
    det = float(np.linalg.det(mat))
    if abs(det - 1.0) > ROTATION_TOLERANCE:
        r.fail(where, f"has det {det:.6g}, not +1 (a reflection is not a rotation)")
    return mat


def _urdf_robot(r: _Reader, path: Path, raw: dict) -> tuple[Chain, Path]:
    """The spatial chain of a `robot: {urdf: ..., tip: ..., ...}` mapping, and the URDF's path."""
    r.mapping("robot", raw, URDF_KEYS)
    if "urdf" not in raw:
        r.fail("robot.urdf", "missing (path of the URDF file, relative to this scenario, or example-robot-data:REL)")
    given = raw["urdf"]
    if not isinstance(given, str) or not given or len(given) > MAX_PATH or "\0" in given:
        r.fail("robot.urdf", f"expected a file path, got {short_repr(given)}")
    if given.startswith(EXAMPLE_ROBOT_DATA):
        urdf = EXAMPLE_ROBOTS / given[len(EXAMPLE_ROBOT_DATA) :]
        if not EXAMPLE_ROBOTS.is_dir():
            r.fail("robot.urdf", f"example-robot-data is not installed (no {EXAMPLE_ROBOTS})")
    else:
        urdf = path.parent / given
    try:
        urdf = urdf.resolve()
    except (OSError, RuntimeError, ValueError) as exc:
        r.fail("robot.urdf", f"cannot resolve {short_repr(given)}: {exc}")
    kwargs: dict = {}
    for key in ("tip", "base", "name"):
        if key in raw:
            if not isinstance(raw[key], str) or not raw[key]:
                r.fail(f"robot.{key}", f"expected a name, got {short_repr(raw[key])}")
            kwargs[key] = raw[key]
    if "lock" in raw:
        lock = raw["lock"]
        if not isinstance(lock, list) or any(not isinstance(j, str) or not j for j in lock):
            r.fail("robot.lock", f"expected a list of joint names, got {short_repr(lock)}")
        kwargs["lock"] = tuple(lock)
    if "gravity" in raw:
        kwargs["gravity"] = r.number("robot.gravity", raw["gravity"], minimum=0.0)
    try:
        return load_urdf(urdf, **kwargs), urdf
    except InputFileError as exc:
        r.fail("robot", str(exc))


def _damping(r: _Reader, raw, n: int):
    if isinstance(raw, dict):
        r.mapping("controller.K_d", raw, ("design", "zeta"))
        if raw.get("design") not in DAMPING_DESIGNS:
            r.fail(
                "controller.K_d.design",
                f"expected one of {', '.join(DAMPING_DESIGNS)}, got {short_repr(raw.get('design'))}",
            )
        if "zeta" not in raw:
            r.fail("controller.K_d.zeta", "missing (the damping factor of the design)")
        return DampingDesign(raw["design"], r.number("controller.K_d.zeta", raw["zeta"], positive=True))
    return r.gain("controller.K_d", raw, n)


def _wall(r: _Reader, raw, spatial: bool = False) -> Wall | None:
    if raw is None:
        return None
    if spatial:
        r.fail("wall", "not supported for a spatial (URDF) arm: the wall is a line in a planar arm's x-y plane")
    r.mapping("wall", raw, ("point", "normal", "stiffness", "damping"))
    for key in ("point", "normal", "stiffness", "damping"):
        if key not in raw:
            r.fail(f"wall.{key}", "missing")
    normal = r.vector("wall.normal", raw["normal"], 2)
    length = float(np.hypot(*normal))
    if length < 1e-12:
        r.fail("wall.normal", "must not be the zero vector")
    return Wall(
        point=r.vector("wall.point", raw["point"], 2),
        normal=normal / length,
        stiffness=r.number("wall.stiffness", raw["stiffness"], positive=True),
        damping=r.number("wall.damping", raw["damping"], minimum=0.0),
    )


def _noise(r: _Reader, raw, n: int, dt: float) -> Noise | None:
    if raw is None:
        return None
    r.mapping("noise", raw, ("seed", "q", "dq"))
    seed = raw.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        r.fail("noise.seed", f"expected a non-negative integer (runs are seeded), got {short_repr(seed)}")
    channels = {}
    for key in ("q", "dq"):
        if key not in raw:
            channels[key] = None
            continue
        where = f"noise.{key}"
        ch = r.mapping(where, raw[key], ("power", "sample_time"))
        for sub in ("power", "sample_time"):
            if sub not in ch:
                r.fail(f"{where}.{sub}", "missing")
        power = ch["power"]
        power = (
            r.vector(f"{where}.power", power, n, minimum=0.0)
            if isinstance(power, list)
            else np.full(n, r.number(f"{where}.power", power, minimum=0.0))
        )
        ts = r.number(f"{where}.sample_time", ch["sample_time"], positive=True)
        _steps(r, f"{where}.sample_time", ts, dt, "(noise is held over whole steps)")
        std = float(np.sqrt(np.max(power) / ts))
        bound = MAX_ANGLE if key == "q" else MAX_SPEED
        if std > bound:
            r.fail(
                f"{where}.power",
                f"gives a standard deviation sqrt(power / sample_time) = {std:g}, beyond "
                f"{bound:g} {'rad' if key == 'q' else 'rad/s'} (the bound of the state itself)",
            )
        channels[key] = NoiseChannel(power=power, sample_time=ts)
    if channels["q"] is None and channels["dq"] is None:
        r.fail("noise", "needs q and/or dq")
    return Noise(seed=seed, q=channels["q"], dq=channels["dq"])


def parse_scenario(data, path, generated=None) -> Scenario:
    """Validate an already-parsed YAML document (robot path relative to the file);
    generated: the folder of the robot's generated code (default: found by sim.api)."""
    path = Path(path)
    r = _Reader(path)
    if data is None:
        r.fail("<file>", "empty file")
    r.mapping("", data, TOP_KEYS)
    if "robot" not in data:
        r.fail("robot", "missing (path of the robot file, relative to this scenario)")
    robot: Robot | Chain
    if isinstance(data["robot"], dict):
        robot, robot_path = _urdf_robot(r, path, data["robot"])
    else:
        if not isinstance(data["robot"], str) or not data["robot"]:
            r.fail("robot", f"expected a file path (or a mapping {{urdf: ..., tip: ...}}), got {_kind(data['robot'])}")
        if len(data["robot"]) > MAX_PATH or "\0" in data["robot"]:
            r.fail(
                "robot",
                f"not a usable file path (longer than {MAX_PATH} characters or holding a NUL): "
                f"{short_repr(data['robot'])}",
            )
        try:
            robot_path = (path.parent / data["robot"]).resolve()
        except (OSError, RuntimeError, ValueError) as exc:  # e.g. a symlink loop
            r.fail("robot", f"cannot resolve {short_repr(data['robot'])}: {exc}")
        if robot_path.suffix.lower() == ".urdf":
            r.fail("robot", "a URDF is given as a mapping {urdf: PATH, tip: LINK, lock: [...], name: NAME}")
        try:
            robot = load_robot(robot_path)
        except RobotFileError as exc:
            r.fail("robot", str(exc))
    spatial = isinstance(robot, Chain)
    n = robot.dof

    task = data.get("task")
    if task is not None and (isinstance(task, bool) or not isinstance(task, int) or task < 1):
        r.fail("task", f"expected a positive task number, got {short_repr(task)}")
    title = data.get("title", "")
    if not isinstance(title, str):
        r.fail("title", f"expected text, got {_kind(title)}")
    if "duration" not in data:
        r.fail("duration", "missing (seconds of simulated time)")
    duration = r.number("duration", data["duration"], positive=True)
    dt = r.number("dt", data.get("dt", DEFAULT_DT), positive=True)
    if not DT_RANGE[0] <= dt <= DT_RANGE[1]:
        r.fail(
            "dt",
            f"must lie in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s (below 1 ns, e.g. a subnormal, the step "
            f"count overflows and t = k dt loses its digits), got {short_repr(data.get('dt'))}",
        )
    n_steps = _steps(r, "duration", duration, dt, "")
    q0 = r.angles(data, "", "q0", n, required=True)
    dq0 = r.angles(data, "", "dq0", n, required=False, default=np.zeros(n), bound=MAX_SPEED, unit="rad/s")
    damping = (
        r.vector("joint_damping", data["joint_damping"], n, minimum=0.0)
        if "joint_damping" in data
        else manifest.default_joint_damping(robot)
    )

    def table() -> dict[str, manifest.Controller]:
        try:
            return _remember(manifest.for_robot(robot, generated).controllers)
        except manifest.GeneratedCodeError as exc:
            r.fail("robot", str(exc))

    controller = _controller(r, data.get("controller"), n, table)
    observer_gain = None
    if "observer" in data:
        obs = r.mapping("observer", data["observer"], ("K_I",))
        if "K_I" not in obs:
            r.fail("observer.K_I", "missing (the observer gain)")
        observer_gain = r.gain("observer.K_I", obs["K_I"], n)
        rate = float(np.max(np.abs(np.linalg.eigvals(observer_gain))))
        if rate * dt >= 1.0:
            r.fail("observer.K_I", f"K_I dt = {rate * dt:g} >= 1: the step-rate observer would oscillate or diverge")
    output_every = r.number("output_every", data.get("output_every", max(DEFAULT_OUTPUT_EVERY, dt)), positive=True)
    stride = _steps(r, "output_every", output_every, dt, "(rows are taken every k steps)")
    figures = data.get("figures", [])
    if not isinstance(figures, list) or any(not isinstance(f, str) or f not in FIGURE_PANELS for f in figures):
        r.fail("figures", f"expected a list of panels from {', '.join(FIGURE_PANELS)}, got {short_repr(figures)}")
    report = data.get("report", {})
    if not isinstance(report, dict):
        r.fail("report", f"expected a mapping (figure, claim, stated), got {_kind(report)}")
    r.mapping("report", report, ("figure", "claim", "stated"))
    if "claim" in report and not isinstance(report["claim"], str):
        r.fail("report.claim", f"expected text, got {_kind(report['claim'])}")
    if "stated" in report and not isinstance(report["stated"], dict):
        r.fail("report.stated", f"expected a mapping of the report's stated values, got {_kind(report['stated'])}")
    return Scenario(
        path=path,
        robot=robot,
        robot_path=robot_path,
        duration=duration,
        dt=dt,
        n_steps=n_steps,
        q0=q0,
        dq0=dq0,
        joint_damping=damping,
        controller=controller,
        observer_gain=observer_gain,
        wall=_wall(r, data.get("wall"), spatial),
        noise=_noise(r, data.get("noise"), n, dt),
        output_every=stride,
        task=task,
        title=title,
        figures=tuple(figures),
        report=report,
        generated=None if generated is None else Path(generated),
    )


def load_scenario(path, generated=None) -> Scenario:
    """Read and validate a scenario file. Raises ScenarioError with one line."""
    return parse_scenario(load_yaml(path, ScenarioError), path, generated)


def scenario_chain(path) -> Chain | None:
    """The spatial chain a scenario file's `robot: {urdf: ..., tip: ...}` mapping names, read and checked as
    parse_scenario reads it, without the rest of the file (None: the robot is a planar robot file). Raises
    ScenarioError with one line."""
    path = Path(path)
    data = load_yaml(path, ScenarioError)
    if not isinstance(data, dict) or not isinstance(data.get("robot"), dict):
        return None
    return _urdf_robot(_Reader(path), path, data["robot"])[0]
