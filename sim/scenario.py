"""Scenario file: load and validate one simulation run described in YAML.

A scenario holds every number of a run (robot file, duration, step, start
state, controller and gains, targets, wall, noise, observer gain). Only the
fields a run uses are needed: a free fall is ``robot``, ``duration``, ``dt``,
``q0_deg``. Every problem is one line ``FILE: FIELD: PROBLEM`` through
:class:`ScenarioError`; validation never touches the generated code, so a bad
file is rejected before anything runs or is written.

Gains are given as a scalar (k I), a list (diagonal) or a list of rows (full
matrix). Design-time values that need the model (K_d from the square-root
design, x_d = FK(q_d)) stay symbolic here as :class:`DampingDesign` or
``x_d=None`` with ``q_d`` set, and are resolved by ``sim.gains``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from derive.robot import Robot, RobotFileError, load_robot

DEFAULT_DT = 1e-3
DEFAULT_OUTPUT_EVERY = 1e-2
MAX_STEPS = 5_000_000          # 5e6 steps x ~40 doubles of record = 1.6 GB: the practical ceiling

# Controller name -> (required keys, optional keys). Names are the generated functions.
CONTROLLERS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "none": ((), ()),
    "gravity_compensation": ((), ()),
    "joint_pd": (("K_p", "K_d"), ()),
    "joint_pd_uncompensated": (("K_p", "K_d"), ()),
    "cartesian_impedance": (("K", "D"), ()),
    "complete_control": (("K", "D", "D_null"), ("k_s", "m_threshold", "eps", "lam")),
    "complete_control_static": (("K", "D", "D_null"), ("k_s", "m_threshold", "eps", "lam")),
    "complete_control_report": (("K", "D", "D_null"), ("k_s", "m_threshold", "eps", "lam")),
    "operational_space_control": (("K", "D", "D_null"), ("lam", "friction")),
}
JOINT_TARGET_CONTROLLERS = ("joint_pd", "joint_pd_uncompensated")
CARTESIAN_CONTROLLERS = ("cartesian_impedance", "complete_control", "complete_control_static",
                         "complete_control_report", "operational_space_control")
DAMPING_DESIGNS = ("sqrt_damping", "symmetric_damping")
FIGURE_PANELS = ("joints", "torques", "tcp_pose", "tcp_velocity", "tcp_path", "observer", "manipulability")

TOP_KEYS = ("task", "title", "robot", "duration", "dt", "q0", "q0_deg", "dq0", "dq0_deg",
            "joint_damping", "controller", "observer", "wall", "noise", "output_every", "figures",
            "report")


class ScenarioError(ValueError):
    """A scenario file is malformed; the message is one line naming file and field."""

    def __init__(self, path, field_name: str, problem: str):
        self.path, self.field, self.problem = str(path), field_name, problem
        super().__init__(f"{path}: {field_name}: {problem}")


@dataclass(frozen=True)
class DampingDesign:
    """K_d designed at q0 from M(q0): 'sqrt_damping' (Problem 2.2.3) or 'symmetric_damping'."""
    method: str
    zeta: float


@dataclass(frozen=True)
class Controller:
    type: str
    q_d: np.ndarray | None = None          # joint target (rad); for Cartesian laws x_d = FK(q_d)
    x_d: np.ndarray | None = None          # TCP target [x, y] (m)
    K_p: np.ndarray | None = None
    K_d: np.ndarray | DampingDesign | None = None
    K: np.ndarray | None = None
    D: np.ndarray | None = None
    D_null: np.ndarray | None = None
    k_s: float = 0.0
    m_threshold: float = 0.0
    eps: float = 1e-6
    lam: float = 0.0
    friction: np.ndarray | None = None     # operational_space_control's b (None: the plant's joint damping)


@dataclass(frozen=True)
class Wall:
    """Half-plane {x : (x - point) . normal >= 0} is free space; normal is unit length."""
    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float


@dataclass(frozen=True)
class NoiseChannel:
    power: np.ndarray          # per joint, Simulink "noise power" (PSD height)
    sample_time: float


@dataclass(frozen=True)
class Noise:
    seed: int
    q: NoiseChannel | None
    dq: NoiseChannel | None


@dataclass(frozen=True)
class Scenario:
    path: Path
    robot: Robot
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
    output_every: int                      # record stride in steps for CSV and figures
    task: int | None = None
    title: str = ""
    figures: tuple[str, ...] = ()
    report: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def dof(self) -> int:
        return self.robot.dof


class _Reader:
    """Typed field access that raises ScenarioError naming the field."""

    def __init__(self, path):
        self.path = path

    def fail(self, where: str, problem: str):
        raise ScenarioError(self.path, where, problem)

    def mapping(self, where: str, value, keys: tuple[str, ...]) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected a mapping, got {_kind(value)}")
        prefix = f"{where}." if where else ""
        for key in value:
            if key not in keys:
                self.fail(f"{prefix}{key}", f"unknown key (expected one of {', '.join(keys)})")
        return value

    def number(self, where: str, value, *, minimum=None, positive=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {_kind(value)} {value!r}")
        x = float(value)
        if not math.isfinite(x):
            self.fail(where, f"must be finite, got {value!r}")
        if positive and x <= 0:
            self.fail(where, f"must be > 0, got {value!r}")
        if minimum is not None and x < minimum:
            self.fail(where, f"must be >= {minimum}, got {value!r}")
        return x

    def vector(self, where: str, value, n: int, *, minimum=None) -> np.ndarray:
        if not isinstance(value, list):
            self.fail(where, f"expected a list of {n} numbers, got {_kind(value)}")
        if len(value) != n:
            self.fail(where, f"expected {n} numbers, got {len(value)}")
        return np.array([self.number(f"{where}[{i}]", v, minimum=minimum) for i, v in enumerate(value)])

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
        if np.min(np.linalg.eigvalsh(sym)) < -1e-12 * max(1.0, np.max(np.abs(sym))):
            self.fail(where, "must be positive semidefinite (a gain that pumps energy in)")
        return mat

    def angles(self, data: dict, where: str, key: str, n: int, required: bool, default=None):
        """`key` in radians or `key_deg` in degrees, exactly one of them."""
        rad, deg = key in data, f"{key}_deg" in data
        prefix = f"{where}." if where else ""
        if rad and deg:
            self.fail(f"{prefix}{key}", f"give {key} (rad) or {key}_deg (degrees), not both")
        if rad:
            return self.vector(f"{prefix}{key}", data[key], n)
        if deg:
            return np.radians(self.vector(f"{prefix}{key}_deg", data[f"{key}_deg"], n))
        if required:
            self.fail(f"{prefix}{key}_deg", f"missing (give {key}_deg in degrees or {key} in radians)")
        return default


def _kind(value) -> str:
    return "nothing" if value is None else type(value).__name__


def _steps(r: _Reader, where: str, span: float, dt: float, what: str) -> int:
    k = round(span / dt)
    if k < 1 or abs(k * dt - span) > 1e-9 * max(span, dt):
        r.fail(where, f"must be a whole number of steps dt={dt:g}, got {span:g} ({span / dt:g} steps) {what}")
    return k


def _controller(r: _Reader, raw, n: int) -> Controller:
    if raw is None:
        return Controller(type="none")
    if not isinstance(raw, dict):
        r.fail("controller", f"expected a mapping with a 'type', got {_kind(raw)}")
    ctype = raw.get("type")
    if ctype not in CONTROLLERS:
        r.fail("controller.type", f"expected one of {', '.join(CONTROLLERS)}, got {ctype!r}")
    required, optional = CONTROLLERS[ctype]
    targets: tuple[str, ...] = ()
    if ctype in JOINT_TARGET_CONTROLLERS:
        targets = ("q_d", "q_d_deg")
    elif ctype in CARTESIAN_CONTROLLERS:
        targets = ("x_d", "q_d", "q_d_deg")
    r.mapping("controller", raw, ("type",) + targets + required + optional)
    for key in required:
        if key not in raw:
            r.fail(f"controller.{key}", f"missing (required by {ctype})")
    kw: dict = {"type": ctype}
    if ctype in JOINT_TARGET_CONTROLLERS:
        kw["q_d"] = r.angles(raw, "controller", "q_d", n, required=True)
        kw["K_p"] = r.gain("controller.K_p", raw["K_p"], n)
        kw["K_d"] = _damping(r, raw["K_d"], n)
    elif ctype in CARTESIAN_CONTROLLERS:
        q_d = r.angles(raw, "controller", "q_d", n, required=False)
        if ("x_d" in raw) == (q_d is not None):
            r.fail("controller.x_d", "give exactly one of x_d [x, y] or a joint target q_d / q_d_deg (x_d = FK(q_d))")
        kw["q_d"] = q_d
        kw["x_d"] = r.vector("controller.x_d", raw["x_d"], 2) if "x_d" in raw else None
        kw["K"] = r.gain("controller.K", raw["K"], 2)
        kw["D"] = r.gain("controller.D", raw["D"], 2)
        if "D_null" in required:
            kw["D_null"] = r.gain("controller.D_null", raw["D_null"], n)
            for key in ("k_s", "m_threshold", "eps", "lam"):
                if key in raw and key in optional:
                    kw[key] = r.number(f"controller.{key}", raw[key], minimum=0.0)
            if kw.get("k_s", 0.0) > 0 and kw.get("m_threshold", 0.0) <= 0:
                r.fail("controller.m_threshold", "must be > 0 when k_s > 0 (the avoidance is active below it)")
            if kw.get("k_s", 0.0) > 0 and kw.get("eps", 1e-6) <= 0:
                r.fail("controller.eps", "must be > 0 when k_s > 0 (it keeps the torque finite at m = 0)")
        if "friction" in raw:
            kw["friction"] = r.vector("controller.friction", raw["friction"], n, minimum=0.0)
    return Controller(**kw)


def _damping(r: _Reader, raw, n: int):
    if isinstance(raw, dict):
        r.mapping("controller.K_d", raw, ("design", "zeta"))
        if raw.get("design") not in DAMPING_DESIGNS:
            r.fail("controller.K_d.design", f"expected one of {', '.join(DAMPING_DESIGNS)}, got {raw.get('design')!r}")
        if "zeta" not in raw:
            r.fail("controller.K_d.zeta", "missing (the damping factor of the design)")
        return DampingDesign(raw["design"], r.number("controller.K_d.zeta", raw["zeta"], positive=True))
    return r.gain("controller.K_d", raw, n)


def _wall(r: _Reader, raw) -> Wall | None:
    if raw is None:
        return None
    r.mapping("wall", raw, ("point", "normal", "stiffness", "damping"))
    for key in ("point", "normal", "stiffness", "damping"):
        if key not in raw:
            r.fail(f"wall.{key}", "missing")
    normal = r.vector("wall.normal", raw["normal"], 2)
    length = float(np.hypot(*normal))
    if length < 1e-12:
        r.fail("wall.normal", "must not be the zero vector")
    return Wall(point=r.vector("wall.point", raw["point"], 2), normal=normal / length,
                stiffness=r.number("wall.stiffness", raw["stiffness"], positive=True),
                damping=r.number("wall.damping", raw["damping"], minimum=0.0))


def _noise(r: _Reader, raw, n: int, dt: float) -> Noise | None:
    if raw is None:
        return None
    r.mapping("noise", raw, ("seed", "q", "dq"))
    seed = raw.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        r.fail("noise.seed", f"expected a non-negative integer (runs are seeded), got {seed!r}")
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
        power = (r.vector(f"{where}.power", power, n, minimum=0.0) if isinstance(power, list)
                 else np.full(n, r.number(f"{where}.power", power, minimum=0.0)))
        ts = r.number(f"{where}.sample_time", ch["sample_time"], positive=True)
        _steps(r, f"{where}.sample_time", ts, dt, "(noise is held over whole steps)")
        channels[key] = NoiseChannel(power=power, sample_time=ts)
    if channels["q"] is None and channels["dq"] is None:
        r.fail("noise", "needs q and/or dq")
    return Noise(seed=seed, q=channels["q"], dq=channels["dq"])


def parse_scenario(data, path) -> Scenario:
    """Validate an already-parsed YAML document (robot path relative to the file)."""
    path = Path(path)
    r = _Reader(path)
    if data is None:
        r.fail("<file>", "empty file")
    r.mapping("", data, TOP_KEYS)
    if "robot" not in data:
        r.fail("robot", "missing (path of the robot file, relative to this scenario)")
    if not isinstance(data["robot"], str) or not data["robot"]:
        r.fail("robot", f"expected a file path, got {_kind(data['robot'])}")
    robot_path = (path.parent / data["robot"]).resolve()
    try:
        robot = load_robot(robot_path)
    except RobotFileError as exc:
        r.fail("robot", str(exc))
    n = robot.dof

    task = data.get("task")
    if task is not None and (isinstance(task, bool) or not isinstance(task, int) or task < 1):
        r.fail("task", f"expected a positive task number, got {task!r}")
    title = data.get("title", "")
    if not isinstance(title, str):
        r.fail("title", f"expected text, got {_kind(title)}")
    if "duration" not in data:
        r.fail("duration", "missing (seconds of simulated time)")
    duration = r.number("duration", data["duration"], positive=True)
    dt = r.number("dt", data.get("dt", DEFAULT_DT), positive=True)
    n_steps = _steps(r, "duration", duration, dt, "")
    if n_steps > MAX_STEPS:
        r.fail("duration", f"{n_steps} steps exceed the limit of {MAX_STEPS} (raise dt or shorten the run)")
    q0 = r.angles(data, "", "q0", n, required=True)
    dq0 = r.angles(data, "", "dq0", n, required=False, default=np.zeros(n))
    damping = (r.vector("joint_damping", data["joint_damping"], n, minimum=0.0) if "joint_damping" in data
               else np.array([float(link.damping) for link in robot.links]))
    controller = _controller(r, data.get("controller"), n)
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
    if not isinstance(figures, list) or any(f not in FIGURE_PANELS for f in figures):
        r.fail("figures", f"expected a list of panels from {', '.join(FIGURE_PANELS)}, got {figures!r}")
    report = data.get("report", {})
    if not isinstance(report, dict):
        r.fail("report", f"expected a mapping (figure, claim, stated), got {_kind(report)}")
    r.mapping("report", report, ("figure", "claim", "stated"))
    if "claim" in report and not isinstance(report["claim"], str):
        r.fail("report.claim", f"expected text, got {_kind(report['claim'])}")
    if "stated" in report and not isinstance(report["stated"], dict):
        r.fail("report.stated", f"expected a mapping of the report's stated values, got {_kind(report['stated'])}")
    return Scenario(path=path, robot=robot, robot_path=robot_path, duration=duration, dt=dt, n_steps=n_steps,
                    q0=q0, dq0=dq0, joint_damping=damping, controller=controller, observer_gain=observer_gain,
                    wall=_wall(r, data.get("wall")), noise=_noise(r, data.get("noise"), n, dt),
                    output_every=stride, task=task, title=title, figures=tuple(figures), report=report)


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file. Raises ScenarioError with one line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(path, "<file>", f"cannot read: {exc.strerror or exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ScenarioError(path, "<file>", f"invalid YAML{where}: {problem}") from None
    return parse_scenario(data, path)
