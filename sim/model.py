"""Design-time and analysis access to the generated model terms.

build/sim/libsim_<robot>.so contains the generated C (generated/c/<robot>.c
and <robot>_batch.c) next to the loop, so the very functions the loop
integrates are callable here too, declared from the contract in
docs/c_api.md. Each method takes one state (shape (n,)) or a batch of rows
(shape (rows, n)), the latter through the generated *_batch entry points.
Used once per run (M(q0) for the damping design, FK(q_d) for Cartesian
targets) and for post-processing; never per step of a simulation.
"""
from __future__ import annotations

import functools

import cffi
import numpy as np

from derive.robot import Robot

from . import native

# name -> (argument kinds before params, output shape); "v" n-vector, "s" scalar
_FUNCTIONS = {
    "fk": (("v",), ("3",)),
    "jacobian": (("v",), ("3", "n")),
    "mass_matrix": (("v",), ("n", "n")),
    "gravity_torque": (("v",), ("n",)),
    "momentum": (("v", "v"), ("n",)),
    "forward_dynamics": (("v", "v", "v"), ("n",)),
    "manipulability": (("v",), ()),
    "manipulability_report": (("v",), ()),
    "nullspace_projector": (("v", "s"), ("n", "n")),
    "nullspace_projector_static": (("v", "s"), ("n", "n")),
}


def _cdef(name: str, n: int) -> str:
    lines = [f"typedef struct {{ double length[{n}], mass[{n}], com[{n}], inertia[{n}], gravity; }} {name}_params;"]
    for fn, (kinds, _) in _FUNCTIONS.items():
        args = ", ".join("const double *" if k == "v" else "double" for k in kinds)
        lines.append(f"void {name}_{fn}({args}, const {name}_params *p, double *out);")
        lines.append(f"void {name}_{fn}_batch(size_t count, {', '.join('const double *' for _ in kinds)}, "
                     f"const {name}_params *p, double *out);")
    return "\n".join(lines)


class GeneratedModel:
    """Numeric model terms of one robot from the generated C, at the robot file's parameters."""

    def __init__(self, robot: Robot):
        loop = native.load(robot.name)
        if loop.dof != robot.dof:
            raise native.SimulationError(
                f"{loop.path}: built for {loop.dof} joints, robot file {robot.source} has {robot.dof}")
        self.n, self.name = loop.dof, robot.name
        self._ffi = cffi.FFI()
        self._ffi.cdef(_cdef(robot.name, self.n))
        self._lib = self._ffi.dlopen(str(loop.path))
        self._params = self._ffi.new(f"{robot.name}_params *")
        for i, link in enumerate(robot.links):
            self._params.length[i] = float(link.length)
            self._params.mass[i] = float(link.mass)
            self._params.com[i] = float(link.com)
            self._params.inertia[i] = float(link.inertia)
        self._params.gravity = float(robot.gravity)

    def _call(self, fn: str, *args):
        kinds, shape = _FUNCTIONS[fn]
        shape = tuple(3 if s == "3" else self.n for s in shape)
        vectors = [np.asarray(a, dtype=np.float64) for a, k in zip(args, kinds) if k == "v"]
        batch = vectors[0].ndim == 2
        rows = vectors[0].shape[0] if batch else 1
        keep, cargs = [], []
        for kind, a in zip(kinds, args):
            if kind == "v":
                arr = np.ascontiguousarray(a, dtype=np.float64)
                if arr.shape != ((rows, self.n) if batch else (self.n,)):
                    raise ValueError(f"{fn}: expected shape {(rows, self.n) if batch else (self.n,)}, got {arr.shape}")
            else:
                arr = np.full(rows, float(a)) if batch else float(a)
            keep.append(arr)
            cargs.append(self._ffi.from_buffer("double[]", arr) if isinstance(arr, np.ndarray) else arr)
        out = np.empty((rows,) + shape if batch else (shape or (1,)))
        target = self._ffi.from_buffer("double[]", out)
        if batch:
            getattr(self._lib, f"{self.name}_{fn}_batch")(rows, *cargs, self._params, target)
            return out
        getattr(self._lib, f"{self.name}_{fn}")(*cargs, self._params, target)
        return out[0] if not shape else out

    def fk(self, q): return self._call("fk", q)
    def jacobian(self, q): return self._call("jacobian", q)
    def mass_matrix(self, q): return self._call("mass_matrix", q)
    def gravity_torque(self, q): return self._call("gravity_torque", q)
    def momentum(self, q, dq): return self._call("momentum", q, dq)
    def forward_dynamics(self, q, dq, tau): return self._call("forward_dynamics", q, dq, tau)
    def manipulability(self, q): return self._call("manipulability", q)
    def manipulability_report(self, q): return self._call("manipulability_report", q)
    def nullspace_projector(self, q, lam=0.0): return self._call("nullspace_projector", q, lam)
    def nullspace_projector_static(self, q, lam=0.0): return self._call("nullspace_projector_static", q, lam)


@functools.lru_cache(maxsize=None)
def generated_model(robot: Robot) -> GeneratedModel:
    return GeneratedModel(robot)
