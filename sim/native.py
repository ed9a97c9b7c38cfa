"""The C inner loop (sim/csrc) loaded with cffi in ABI mode.

build/sim/libsim_<robot>.so holds sim_loop.c compiled together with the
generated generated/c/<robot>.c (rules in mk/sim.mk). The cdef is read from
sim_loop.h itself, so the Python and C views of the structs cannot drift.
"""
from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

import cffi
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HEADER = Path(__file__).resolve().parent / "csrc" / "sim_loop.h"
BUILD_DIR = ROOT / "build" / "sim"

CONTROLLER_CODES = {
    "none": 0, "gravity_compensation": 1, "joint_pd": 2, "joint_pd_uncompensated": 3,
    "cartesian_impedance": 4, "complete_control": 5, "complete_control_static": 6,
    "complete_control_report": 7, "operational_space_control": 8,
}
# Record arrays: name -> columns per row (n means the joint count).
RECORD_FIELDS = {
    "q": "n", "dq": "n", "q_meas": "n", "dq_meas": "n", "tau": "n", "tau_task": "n", "tau_hat": "n",
    "tau_contact": "n", "tau_friction": "n", "pose": 3, "tcp_velocity": 3, "contact_force": 2,
    "penetration": 1, "manipulability": 2,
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
    path: Path
    dof: int


def library_path(robot_name: str, build_dir: Path = BUILD_DIR) -> Path:
    return Path(build_dir) / f"libsim_{robot_name}.so"


@functools.lru_cache(maxsize=None)
def load(robot_name: str, build_dir: Path = BUILD_DIR) -> NativeLoop:
    """The loop library of robot_name from build_dir (make sim-lib SIM_BUILD=... builds another)."""
    path = library_path(robot_name, build_dir)
    if not path.exists():
        raise SimulationError(f"{path}: missing; build it with `make sim-lib` (a robot other than the checked-in "
                              f"one: `make sim-lib SIM_EXTRA_ROBOTS=<its robot file>`)")
    ffi = cffi.FFI()
    ffi.cdef(_cdef_text())
    lib = ffi.dlopen(str(path))
    return NativeLoop(ffi=ffi, lib=lib, path=path, dof=int(lib.sim_dof()))


def _contiguous(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def allocate_record(n: int, n_steps: int) -> dict[str, np.ndarray]:
    return {name: np.empty((n_steps + 1, n if cols == "n" else cols)) for name, cols in RECORD_FIELDS.items()}


def run(robot_name: str, config: dict, q0, dq0, n_steps: int, timings: dict | None = None,
        record: dict[str, np.ndarray] | None = None, build_dir: Path = BUILD_DIR) -> dict[str, np.ndarray]:
    """Run the C loop, then derive the output columns; config maps sim_config
    field names to values (arrays or scalars).

    Returns the record arrays, each (n_steps + 1, columns); timings (if given)
    gets the seconds of the loop ("loop") and of the derivation ("outputs").
    `record` may pass preallocated arrays (allocate_record), e.g. to time the
    loop without first-touch page faults; build_dir selects another build of
    the library. Raises SimulationError with the loop's one-line message on
    failure.
    """
    native = load(robot_name, build_dir)
    ffi, n = native.ffi, native.dof
    keep = []                                          # buffers must outlive the call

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
        record = allocate_record(n, n_steps)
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
    return library_path(robot_name).exists()


__all__ = ["CONTROLLER_CODES", "NativeLoop", "SimulationError", "is_available", "library_path", "load", "run"]
