"""Design-time and analysis access to the generated model terms.

The loop library (sim/build.py) contains the robot's generated C
(<robot>.c and <robot>_batch.c) next to the loop, so the very functions the
loop integrates are callable here too, declared from the manifest's cffi
declarations (api/<robot>.json "cdef"). Every function of the manifest is a
method, named as in the spec (model.fk(q), model.nullspace_projector(q, lam)),
its inputs in the spec's order, regularisers defaulting to the generated
functions' defaults; the functions that carry the observer's state are not
exposed. Each takes one state (inputs of their own shape) or a batch of rows
(one more leading dimension on the first array input), the latter through the
generated *_batch entry points; one output is returned as an array (a float
for a scalar one), several as a tuple. Used once per run (M(q0) for the
damping design, FK(q_d) for Cartesian targets) and for post-processing; never
per step of a simulation.
"""

from __future__ import annotations

import functools

import cffi
import numpy as np

from derive.robot import Robot

from . import native


class GeneratedModel:
    """Numeric model terms of one robot from the generated C, at the robot file's parameters."""

    def __init__(self, robot: Robot, generated=None):
        loop = native.for_robot(robot, generated)
        api = loop.api
        self.n, self.name, self.api = loop.dof, robot.name, api
        self._ffi = cffi.FFI()
        self._ffi.cdef(api.data["cdef"].replace("{REAL}", "double"))
        self._lib = self._ffi.dlopen(str(loop.path))
        self._params = self._ffi.new(f"{api.data['c']['params']} *")
        values = api.param_vector(robot)
        for group in api.data["params"]:
            chunk = values[group["offset"] : group["offset"] + group["count"]]
            if group["scalar"]:
                setattr(self._params, group["name"], float(chunk[0]))
            else:
                field = getattr(self._params, group["name"])
                for i, v in enumerate(chunk):
                    field[i] = float(v)
        self.functions = {name: fn for name, fn in api.functions.items() if not fn["uses_state"]}

    def __getattr__(self, name: str):
        functions = self.__dict__.get("functions", {})
        if name not in functions:
            raise AttributeError(f"{type(self).__name__} of {self.__dict__.get('name')!r} has no function {name!r}")
        fn = functions[name]
        defaults = {r["arg"]: r["default"] for r in fn["regularisers"]}
        names = [a["name"] for a in fn["inputs"]]

        def call(*args, **kwargs):
            if len(args) > len(names):
                raise TypeError(f"{name}() takes {len(names)} inputs ({', '.join(names)}), got {len(args)}")
            given = dict(zip(names, args)) | kwargs
            missing = [a for a in names if a not in given and a not in defaults]
            if missing or set(given) - set(names):
                raise TypeError(
                    f"{name}({', '.join(names)}): missing {missing}, unknown {sorted(set(given) - set(names))}"
                )
            return self._call(fn, [given.get(a, defaults.get(a)) for a in names])

        call.__name__ = name
        call.__doc__ = fn["doc"]
        return call

    def __dir__(self):
        return sorted(set(super().__dir__()) | set(self.functions))

    def _call(self, fn: dict, args: list):
        name = fn["name"]
        arrays = [(a, np.asarray(v, dtype=np.float64)) for a, v in zip(fn["inputs"], args) if a["shape"]]
        first = arrays[0] if arrays else None
        batch = first is not None and first[1].ndim == len(first[0]["shape"]) + 1
        rows = first[1].shape[0] if batch else 1
        keep, cargs = [], []
        for spec, value in zip(fn["inputs"], args):
            if not spec["shape"]:  # a scalar input: per row in a batch
                arr = np.full(rows, float(value)) if batch else float(value)
            else:
                arr = np.ascontiguousarray(value, dtype=np.float64)
                want = ((rows,) if batch else ()) + tuple(spec["shape"])
                if arr.shape != want and arr.reshape(-1).size != int(np.prod(want)):
                    raise ValueError(f"{name}: {spec['name']}: expected shape {want}, got {arr.shape}")
                arr = arr.reshape(-1)
            keep.append(arr)
            cargs.append(self._ffi.from_buffer("double[]", arr) if isinstance(arr, np.ndarray) else arr)
        outs = [np.empty(((rows,) if batch else ()) + tuple(o["shape"]) or (1,)) for o in fn["outputs"]]
        targets = [self._ffi.from_buffer("double[]", o) for o in outs]
        if batch:
            getattr(self._lib, fn["batch"])(rows, *cargs, self._params, *targets)
        else:
            getattr(self._lib, fn["c_name"])(*cargs, self._params, *targets)
            outs = [o[0] if not spec["shape"] else o for o, spec in zip(outs, fn["outputs"])]
        return outs[0] if len(outs) == 1 else tuple(outs)


@functools.cache
def generated_model(robot: Robot, generated=None) -> GeneratedModel:
    return GeneratedModel(robot, generated)
