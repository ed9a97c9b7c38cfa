"""The C inner loop (sim/csrc) loaded with cffi in ABI mode.

libsim_<robot>.so holds sim_loop.c compiled together with the robot's
generated C; sim/build.py builds it on first use into a cache folder keyed by
the hash of its sources, flags and compiler, and reuses it afterwards. The
cdef is read from sim_loop.h itself, so the Python and C views of the structs
cannot drift; controller codes and the parameter layout are the manifest's
(api/<robot>.json), the very table the loop was compiled from.

    load_from(DIR, robot)   the loop of a robot generated into DIR
    load(robot)             the loop of a robot in the repository's generated/
    for_robot(Robot)        the loop of a robot file (generated/, else the cache: sim/api.py)
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

import cffi
import numpy as np

from . import api as manifest
from . import build

HEADER = Path(__file__).resolve().parent / "csrc" / "sim_loop.h"
BUILD_DIR = manifest.CACHE_DIR

# Record arrays: name -> columns per row (n means the joint count; a spatial arm's pose has 12 columns,
# position and R, and its tcp_velocity 6: allocate_record's pose and velocity).
RECORD_FIELDS = {
    "q": "n",
    "dq": "n",
    "q_meas": "n",
    "dq_meas": "n",
    "tau": "n",
    "tau_task": "n",
    "tau_hat": "n",
    "tau_contact": "n",
    "tau_friction": "n",
    "pose": 3,
    "tcp_velocity": 3,
    "contact_force": 2,
    "penetration": 1,
    "manipulability": 2,
}


# sim_run's status codes (sim/csrc/sim_loop.h, enum sim_status).
SIM_NONFINITE_TORQUE, SIM_NONFINITE_STATE, SIM_NONFINITE_INPUT = 2, 3, 4


class SimulationError(RuntimeError):
    """The C loop refused the input or the run went non-finite; one line.

    From run(): `status` is sim_run's code, `rows` the rows recorded before the
    failure and `record` the arrays holding them (for a diagnosis), else None.
    """

    def __init__(self, message: str, status: int | None = None, rows: int = 0, record=None):
        super().__init__(message)
        self.status, self.rows, self.record = status, rows, record


def _cdef_text() -> str:
    text = HEADER.read_text(encoding="utf-8")
    return "\n".join(line for line in text.splitlines() if not line.lstrip().startswith("#"))


@dataclass(frozen=True)
class NativeLoop:
    ffi: cffi.FFI
    lib: object
    path: Path  # the library (in the build cache)
    dof: int
    api: manifest.Api  # the manifest it was built from
    flags: tuple[str, ...]

    def controller_code(self, name: str) -> int:
        """The code of controller `name` in this robot's table."""
        try:
            return self.api.controllers[name].code
        except KeyError:
            raise SimulationError(
                f"{self.api.manifest_path}: robot {self.api.robot} has no controller {name!r} "
                f"(it has {', '.join(self.api.controllers)})"
            ) from None


@functools.cache
def _open(path: Path) -> tuple[cffi.FFI, object]:
    ffi = cffi.FFI()
    ffi.cdef(_cdef_text())
    return ffi, ffi.dlopen(str(path))


def load_from(generated, robot_name: str, native: bool | None = None, cache: Path = BUILD_DIR) -> NativeLoop:
    """The loop library of robot_name generated into the folder `generated`, built into the
    cache on first use (native: None = SIM_NATIVE or the compiler's support, see sim/build.py)."""
    try:
        api = manifest.read(generated, robot_name)
        built = build.build_library(api, native=native, cache=cache)
    except manifest.GeneratedCodeError as exc:
        raise SimulationError(str(exc)) from None
    ffi, lib = _open(built.path)
    loop = NativeLoop(ffi=ffi, lib=lib, path=built.path, dof=int(lib.sim_dof()), api=api, flags=built.flags)
    if loop.dof != api.dof:
        raise SimulationError(f"{built.path}: built for {loop.dof} joints, {api.manifest_path} has {api.dof}")
    return loop


def load(robot_name: str, generated=None, native: bool | None = None) -> NativeLoop:
    """The loop library of robot_name from `generated` (default: the repository's generated/)."""
    return load_from(manifest.GENERATED if generated is None else generated, robot_name, native)


def for_robot(robot, generated=None, native: bool | None = None) -> NativeLoop:
    """The loop library of a robot file's robot (sim/api.py: generated_folder)."""
    try:
        folder = manifest.generated_folder(robot, generated)
    except manifest.GeneratedCodeError as exc:
        raise SimulationError(str(exc)) from None
    return load_from(folder, robot.name, native)


def library_path(robot_name: str, generated=None) -> Path:
    """Where the library of robot_name (in `generated`, default generated/) is, built or not."""
    api = manifest.read(manifest.GENERATED if generated is None else generated, robot_name)
    return build.library_folder(api) / f"libsim_{robot_name}.so"


def _contiguous(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def allocate_record(n: int, n_steps: int, pose: int = 3, velocity: int = 3) -> dict[str, np.ndarray]:
    """The record arrays of a run; pose and velocity: the loop's sim_pose_size(), sim_velocity_size()."""
    sizes = dict(RECORD_FIELDS, pose=pose, tcp_velocity=velocity)
    return {name: np.empty((n_steps + 1, n if cols == "n" else cols)) for name, cols in sizes.items()}


def run(
    robot: str | NativeLoop,
    config: dict,
    q0,
    dq0,
    n_steps: int,
    timings: dict | None = None,
    record: dict[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Run the C loop, then derive the output columns; config maps sim_config
    field names to values (arrays or scalars).

    Returns the record arrays, each (n_steps + 1, columns); timings (if given)
    gets the seconds of the loop ("loop") and of the derivation ("outputs").
    `record` may pass preallocated arrays (allocate_record), e.g. to time the
    loop without first-touch page faults. robot is a loaded library or the
    name of a robot in generated/. Raises SimulationError with the loop's
    one-line message on failure.
    """
    native = load(robot) if isinstance(robot, str) else robot
    ffi, n = native.ffi, native.dof
    params = config.get("params")
    if params is None or np.size(params) != native.lib.sim_param_count():
        raise SimulationError(
            f"config: params must hold the {native.lib.sim_param_count()} values of "
            f"{native.api.manifest_path}'s layout, got {np.size(params) if params is not None else 0}"
        )
    keep = []  # buffers must outlive the call

    def buf(a):
        arr = _contiguous(a)
        keep.append(arr)
        return ffi.from_buffer("double[]", arr)

    cfg = ffi.new("sim_config *")
    for key, value in config.items():
        if value is None:
            continue
        if key in ("wall_point", "wall_normal"):
            setattr(cfg, key, list(map(float, value)))
        elif isinstance(value, np.ndarray):
            setattr(cfg, key, buf(value))
        else:
            setattr(cfg, key, value)
    cfg.n_steps = n_steps
    if record is None:
        record = allocate_record(n, n_steps, int(native.lib.sim_pose_size()), int(native.lib.sim_velocity_size()))
    for name, arr in record.items():
        if arr.shape[0] != n_steps + 1 or not arr.flags.c_contiguous or arr.dtype != np.float64:
            raise ValueError(f"record[{name!r}]: expected C-contiguous float64 with {n_steps + 1} rows")
    rec = ffi.new("sim_record *")
    for name, arr in record.items():
        setattr(rec, name, ffi.from_buffer("double[]", arr))
    rows = ffi.new("long *")
    message = ffi.new("char[]", 512)
    t0 = time.perf_counter()
    status = native.lib.sim_run(cfg, buf(q0), buf(dq0), rec, rows, message, 512)
    t1 = time.perf_counter()
    if status != 0:
        raise SimulationError(ffi.string(message).decode(), status, int(rows[0]), record)
    if native.lib.sim_outputs(cfg, rows[0], rec) != 0:
        raise SimulationError("sim_outputs: a record array is missing")
    if timings is not None:
        timings.update(loop=t1 - t0, outputs=time.perf_counter() - t1)
    return record


def is_available(robot_name: str) -> bool:
    """Whether robot_name's loop can be had: generated in generated/ and a C compiler present."""
    try:
        manifest.read(manifest.GENERATED, robot_name)
        build._tool_identity(build.CC)
    except manifest.GeneratedCodeError:
        return False
    return True


__all__ = ["NativeLoop", "SimulationError", "for_robot", "is_available", "library_path", "load", "load_from", "run"]
