"""A robot's manifest (api/<robot>.json) as the simulator reads it, and where
that robot's generated code is.

The controller table, each controller's inputs, the parameter layout and the
functions all come from the manifest; the simulator keeps no list of them.

Where a robot's generated code is (generated_folder), in this order:
1. the folder given (``python -m sim run --generated DIR``), which must hold
   api/<robot>.json for this robot's values;
2. the repository's generated/, when its manifest is for this robot: same
   name, joint count and exact parameter values (the only parts of a robot file
   the generated code depends on; `damping` is the plant's), so the report's
   arm is never re-derived;
3. otherwise a cache folder <cache>/gen/<robot>-<hash12>, hash = sha256 of the
   robot file's bytes and of the derivation's sources (those of mk/codegen.mk's
   CODEGEN_SOURCES), generated on first use with ``python -m derive`` into a
   temporary sibling and renamed into place, never into generated/.

A robot is a planar robot file's derive.robot.Robot or a spatial chain read from a
URDF (derive.spatial.chain.Chain, from derive.urdf.load_urdf): for a chain the
cache hash also covers the load_urdf arguments that chose it (base, tip, lock,
name, gravity), and the derivation is run with the same flags.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from armgen.paths import PACKAGE, build_root, source_root
from armgen.templates import TEMPLATE_ROOT
from derive.spatial.chain import Chain

ROOT = source_root()  # the repository, or the installed package's data (armgen/paths.py)
# The checked-in generated code (a checkout; installed armgen ships none there, so every robot is generated
# into the cache).
GENERATED = ROOT / "generated"
# Built libraries and generated robots; ARMGEN_SIM_CACHE moves it (default: armgen's build root).
CACHE_DIR = Path(os.environ.get("ARMGEN_SIM_CACHE", build_root() / "sim"))
# What a derivation's output depends on besides the robot file (mk/codegen.mk's CODEGEN_SOURCES):
# the packages that derive, and the code templates.
DERIVATION_SOURCES = (
    PACKAGE.parent / "derive",
    PACKAGE,
    TEMPLATE_ROOT / "c",
    TEMPLATE_ROOT / "python",
    TEMPLATE_ROOT / "casadi",
)


def is_spatial(robot) -> bool:
    """Whether robot is a spatial chain read from a URDF (else a planar robot file's Robot)."""
    return isinstance(robot, Chain)


# A spatial chain's parameter groups (the manifest's "params") -> the attribute of each body's Inertial:
# (name, index into the tuple or None for a scalar attribute).
_CHAIN_GROUPS = {
    "mass": ("mass", None),
    "com_x": ("com", 0),
    "com_y": ("com", 1),
    "com_z": ("com", 2),
    "inertia_xx": ("inertia", 0),
    "inertia_xy": ("inertia", 1),
    "inertia_xz": ("inertia", 2),
    "inertia_yy": ("inertia", 3),
    "inertia_yz": ("inertia", 4),
    "inertia_zz": ("inertia", 5),
}


def _group_values(robot, group: dict) -> list:
    """The exact values of one parameter group of the manifest for robot (planar Robot or Chain)."""
    name = group["name"]
    if group["scalar"]:
        return [getattr(robot, name)]
    if is_spatial(robot):
        if name not in _CHAIN_GROUPS:
            raise GeneratedCodeError(f"parameter group {name!r} of the manifest is not a body attribute of a chain")
        attr, index = _CHAIN_GROUPS[name]
        return [getattr(b, attr) if index is None else getattr(b, attr)[index] for b in robot.bodies]
    return [getattr(link, name) for link in robot.links]


def default_joint_damping(robot) -> np.ndarray:
    """The plant's joint friction a robot file gives: the links' damping, or the URDF joints' <dynamics damping>."""
    if is_spatial(robot):
        return np.array([float(j.damping) for j in robot.joints])
    return np.array([float(link.damping) for link in robot.links])


class GeneratedCodeError(RuntimeError):
    """A robot's generated code is missing, is for other values, or could not be generated; one line."""


@dataclass(frozen=True)
class Controller:
    code: int
    name: str
    inputs: tuple[str, ...]  # the law's inputs in call order (then params, then tau)
    task: dict | None  # {"function": ..., "zero": [...]}: its part without nullspace terms
    function: dict | None  # the manifest's function entry (None for code 0, "none")

    def input(self, name: str) -> dict:
        return next(a for a in self.function["inputs"] if a["name"] == name)

    def default(self, name: str):
        """The generated function's default of a regulariser input (e.g. lam), else None."""
        if self.function is None:
            return None
        return next((r["default"] for r in self.function["regularisers"] if r["arg"] == name), None)


@dataclass(frozen=True)
class Api:
    folder: Path  # the generated folder (holding api/, c/, python/, ...)
    data: dict

    @property
    def robot(self) -> str:
        return self.data["robot"]

    @property
    def dof(self) -> int:
        return int(self.data["dof"])

    @property
    def spatial(self) -> bool:
        """Whether the code is a spatial arm's (fk gives position and R; a 6-row task)."""
        fk = next((f for f in self.data["functions"] if f["name"] == "fk"), None)
        return fk is not None and len(fk["outputs"]) == 2

    def file(self, key: str) -> Path:
        """A generated file by its manifest key, e.g. file("c_source") -> DIR/c/arm3.c."""
        return self.folder / self.data["files"][key]

    @functools.cached_property
    def functions(self) -> dict[str, dict]:
        return {f["name"]: f for f in self.data["functions"]}

    @functools.cached_property
    def controllers(self) -> dict[str, Controller]:
        return {
            c["name"]: Controller(
                code=int(c["code"]),
                name=c["name"],
                inputs=tuple(c["inputs"]),
                task=c["task"],
                function=self.functions.get(c["function"]),
            )
            for c in self.data["controllers"]
        }

    def robot_values(self, robot) -> list:
        """The robot's exact parameter values in the manifest's flat layout: an array group is
        the links' attribute of that name, a scalar group the robot's."""
        out = []
        for group in self.data["params"]:
            out.extend(_group_values(robot, group))
        return out

    def param_vector(self, robot) -> np.ndarray:
        """sim_config.params for robot: its values in the layout of the generated code."""
        values = self.robot_values(robot)
        if len(values) != self.data["param_count"]:
            raise GeneratedCodeError(
                f"{self.manifest_path}: {self.data['param_count']} parameters, robot {robot.name} gives {len(values)}"
            )
        return np.array([float(v) for v in values])

    def mismatch(self, robot) -> str | None:
        """Why this manifest is not the generated code of robot (None when it is)."""
        if self.robot != robot.name:
            return f"generated for robot {self.robot!r}, not {robot.name!r}"
        if self.dof != robot.dof:
            return f"generated for {self.dof} joints, the robot file has {robot.dof}"
        if self.spatial != is_spatial(robot):
            return f"generated for a {'spatial' if self.spatial else 'planar'} arm, the robot is not"
        for group in self.data["params"]:
            mine = _group_values(robot, group)
            for i, (theirs, ours) in enumerate(zip(group["exact"], mine)):
                if Fraction(theirs) != Fraction(str(ours)):
                    where = group["name"] if group["scalar"] else f"{group['name']}[{i}]"
                    return f"generated for {where} = {theirs}, the robot file has {ours}"
        return None

    @property
    def manifest_path(self) -> Path:
        return self.folder / "api" / f"{self.robot}.json"


@functools.lru_cache(maxsize=64)
def _read(path: str, mtime_ns: int, size: int) -> dict:
    return json.loads(Path(path).read_text(encoding="utf-8"))


def read(folder, robot_name: str) -> Api:
    """The manifest of robot_name in a generated folder."""
    folder = Path(folder).resolve()
    path = folder / "api" / f"{robot_name}.json"
    try:
        st = path.stat()
        data = _read(str(path), st.st_mtime_ns, st.st_size)
    except FileNotFoundError:
        raise GeneratedCodeError(
            f"{path}: missing (generate the robot into {folder} with "
            f"`python -m derive --robot <robot file> --out {folder}`)"
        ) from None
    except (OSError, ValueError) as exc:
        raise GeneratedCodeError(f"{path}: cannot read the manifest: {exc}") from None
    if data.get("robot") != robot_name:
        raise GeneratedCodeError(f"{path}: names robot {data.get('robot')!r}, expected {robot_name!r}")
    return Api(folder=folder, data=data)


@functools.cache
def sources_digest() -> str:
    """sha256 over the derivation's sources (path within its folder and bytes of each, sorted)."""
    h = hashlib.sha256()
    for top in DERIVATION_SOURCES:
        for path in sorted(Path(top).rglob("*")):
            if path.suffix in (".py", ".j2") and path.is_file() and "__pycache__" not in path.parts:
                rel = f"{Path(top).name}/{path.relative_to(top).as_posix()}"
                h.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def cache_folder(robot, cache: Path = CACHE_DIR) -> Path:
    """Where robot (a derive.robot.Robot) is generated when generated/ does not hold it."""
    h = hashlib.sha256(Path(robot.source).read_bytes() + b"\0" + sources_digest().encode())
    if is_spatial(robot):
        h.update(b"\0" + json.dumps(derive_flags(robot)).encode())
    return Path(cache) / "gen" / f"{robot.name}-{h.hexdigest()[:12]}"


def derive_flags(robot) -> list[str]:
    """The `python -m derive` flags besides --robot and --out that give this robot: for a chain, the
    load_urdf arguments it was read with (docs/urdf_input.md); none for a planar robot file."""
    if not is_spatial(robot):
        return []
    flags = ["--base", robot.base, "--tip", robot.tip, "--name", robot.name, "--gravity", _decimal(robot.gravity)]
    if robot.locked:
        flags += ["--lock", ",".join(robot.locked)]
    return flags


def _decimal(value) -> str:
    """An exact rational as the decimal text the derive CLI reads back to the same value."""
    f = Fraction(str(value))
    text = repr(float(f))
    if Fraction(text) != f:
        raise GeneratedCodeError(f"gravity {value} has no short decimal form to pass to python -m derive")
    return text


def generate(robot, folder: Path) -> Path:
    """Derive robot into folder (absent): into a temporary sibling, then renamed in; a
    concurrent run that finished first wins, a failed one leaves nothing."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{folder.name}-", dir=folder.parent))
    try:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "derive",
                "--robot",
                str(Path(robot.source).resolve()),
                *derive_flags(robot),
                "--out",
                str(tmp),
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or proc.stdout.strip().splitlines() or ["no output"])[-1]
            raise GeneratedCodeError(f"{robot.source}: generating it into the simulator's cache failed: {last}")
        tmp.chmod(0o755)  # mkdtemp's 0700 otherwise
        try:
            os.rename(tmp, folder)
        except OSError:
            if not (folder / "api" / f"{robot.name}.json").exists():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return folder


def generated_folder(robot, generated=None, cache: Path = CACHE_DIR) -> Path:
    """The folder holding robot's generated code (see the module doc); generates it into
    the cache on first use. Raises GeneratedCodeError with one line."""
    if generated is not None:
        api = read(generated, robot.name)
        why = api.mismatch(robot)
        if why:
            raise GeneratedCodeError(f"{api.manifest_path}: {why} ({robot.source}); regenerate it")
        return api.folder
    try:
        if read(GENERATED, robot.name).mismatch(robot) is None:
            return GENERATED.resolve()
    except GeneratedCodeError:
        pass
    folder = cache_folder(robot, cache)
    if not (folder / "api" / f"{robot.name}.json").exists():
        generate(robot, folder)
    return folder


def for_robot(robot, generated=None) -> Api:
    return read(generated_folder(robot, generated), robot.name)
