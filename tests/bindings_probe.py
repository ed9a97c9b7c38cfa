"""Every batch entry point of one bindings library on hostile inputs, at batch
sizes around the SIMD chunk, with the library's raw C calls on caller-made
buffers. Run in a subprocess by test_codegen_make_bindings.py, because what
it looks for ends the process: a sanitizer report, or a fault on a guard page.

    python tests/bindings_probe.py LIB ROBOT_FILE GENERATED_DIR {exact,guard}

exact: numpy arrays of exactly the batch's size (under AddressSanitizer an
       access past either end is reported).
guard: every array is placed against an inaccessible page, once ending at it
       and once starting right after it, so an access outside the array
       faults in the optimised build itself (sanitizers turn vectorisation off).
Prints one line per function; exits 1 if a state with finite inputs gave a
non-finite output.
"""

from __future__ import annotations

import ctypes
import mmap
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import codegen_helpers as h  # noqa: E402

from armgen.modules import import_generated  # noqa: E402

PAGE = mmap.PAGESIZE
_libc = ctypes.CDLL(None, use_errno=True)
_libc.mprotect.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int]


class GuardedArrays:
    """float64 arrays flush against a PROT_NONE page (after the end, or before the start)."""

    def __init__(self):
        self.maps = []

    def array(self, shape, at_end: bool) -> np.ndarray:
        nbytes = int(np.prod(shape, dtype=np.int64)) * 8
        data_pages = max(-(-nbytes // PAGE), 1)
        region = mmap.mmap(-1, (data_pages + 2) * PAGE)
        self.maps.append(region)
        base = ctypes.addressof(ctypes.c_char.from_buffer(region))
        for page in (0, data_pages + 1):  # a guard page on both sides
            if _libc.mprotect(base + page * PAGE, PAGE, 0) != 0:
                raise OSError(ctypes.get_errno(), "mprotect failed")
        offset = (data_pages + 1) * PAGE - nbytes if at_end else PAGE
        return np.frombuffer(region, dtype=np.float64, count=nbytes // 8, offset=offset).reshape(shape)


def batch_call(bindings, fn, arrays: dict, count: int) -> None:
    """arm3_<fn>_batch(count, inputs..., p, outputs or states) on the given buffers."""
    lib, ffi = bindings.lib, bindings.ffi
    robot = bindings_robot(bindings)
    args = [count]
    for arg in fn.inputs:
        if not arg.in_state:
            args.append(ffi.from_buffer(f"{robot}_real[]", arrays[arg.name]))
    args.append(bindings._default_params)
    if fn.uses_state:
        args.append(ffi.cast(f"{robot}_observer_state *", ffi.from_buffer(f"{robot}_real[]", arrays["s"])))
    else:
        args.extend(ffi.from_buffer(f"{robot}_real[]", arrays[f"out:{arg.name}"]) for arg in fn.outputs)
    getattr(lib, f"{robot}_{fn.name}_batch")(*args)


def bindings_robot(bindings) -> str:
    return next(name for name in dir(bindings.lib) if name.endswith("_params_default"))[: -len("_params_default")]


def main(lib_path: str, robot_file: str, generated: str, mode: str) -> int:
    module = h.module_spec(Path(robot_file))
    bindings = import_generated(Path(generated) / "python" / f"{module.robot}_c.py", "_probe_bindings").load(lib_path)
    chunk = h.batch_chunk(Path(generated) / "c" / f"{module.robot}_batch.c", module.robot)
    counts = (0, 1, 3, chunk - 1, chunk, chunk + 1, 2 * chunk + 5)
    guards = GuardedArrays()
    failures = 0
    for fn in module.functions:
        hostile = h.hostile_inputs(fn, module.n, h.seed_of(fn.name), counts[-1])
        finite = h.finite_states(hostile)
        calls = 0
        for count in counts:
            for at_end in (True, False) if mode == "guard" else (None,):

                def buffer(shape):
                    if mode == "guard":
                        return guards.array(shape, at_end)
                    return np.empty(shape, dtype=np.float64)

                arrays = {}
                for arg in fn.inputs:
                    if not arg.in_state:
                        arrays[arg.name] = buffer((count, *arg.shape))
                        arrays[arg.name][...] = hostile[arg.name][:count]
                if fn.uses_state:
                    n = module.n
                    arrays["s"] = buffer((count, 2 * n))
                    for k, name in enumerate(("sigma", "tau_hat")):
                        if name in hostile:
                            arrays["s"][:, k * n : (k + 1) * n] = hostile[name][:count]
                        else:
                            arrays["s"][:, k * n : (k + 1) * n] = np.nan  # observer_init must overwrite it
                    outputs = [arrays["s"]]
                else:
                    for arg in fn.outputs:
                        arrays[f"out:{arg.name}"] = buffer((count, max(arg.size, 1)))
                        arrays[f"out:{arg.name}"][...] = np.nan  # every entry must be written
                    outputs = [arrays[f"out:{arg.name}"] for arg in fn.outputs]
                batch_call(bindings, fn, arrays, count)
                calls += 1
                for out in outputs:
                    rows = out.reshape(count, out.shape[-1])
                    bad = np.flatnonzero(finite[:count] & ~np.all(np.isfinite(rows), axis=1))
                    if bad.size:
                        failures += 1
                        print(
                            f"{fn.name}: count {count}: state {bad[0]} has finite inputs but a non-finite output "
                            f"{rows[bad[0]].tolist()}"
                        )
        print(f"{fn.name}: {calls} batch calls, counts {counts}")
    print(f"probe done: {failures} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:5]))
