"""The bindings library as `make bindings` builds it (derive/bindings.py): with GCC on
x86-64 glibc, the SIMD unity build of arm3_batch.c (glibc libmvec sin/cos,
states in chunks). Its accuracy against the 30-digit SymPy oracle is checked
in test_codegen_equality.py (targets make_bindings, make_bindings_float).
Here:

- the benchmark's loops (mass_matrix, gravity_torque) call vector sin/cos;
- every batch function gives what the portable build's scalar functions give
  on hostile inputs (random, singular, angles of 1e30, NaN, Inf), across
  chunk boundaries: the same non-finite entries, finite entries within 1e-12
  normwise, finite outputs wherever the inputs were finite;
- no batch call touches memory outside the caller's arrays, and every output
  entry is written, at batch sizes around the chunk: guard pages around every
  array in the optimised build itself, and AddressSanitizer + UBSan on the
  same source (their instrumentation turns vectorisation off, hence both).
"""

from __future__ import annotations

import re
import subprocess

import codegen_helpers as h
import numpy as np
import pytest

from armgen.modules import import_generated

ROBOT = "arm3"
C_DIR = h.GENERATED / "c"
FUNCTIONS = [fn.name for fn in h.module_spec(h.ARM3).functions]
PROBE = h.ROOT / "tests" / "bindings_probe.py"
PYTHON = h.ROOT / ".venv" / "bin" / "python"
SANITIZE = ["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    """The make-built library, the portable strict build, and the sanitized make build."""
    portable = tmp_path_factory.mktemp("portable") / "libarm3_portable.so"
    portable_cmd = ["gcc", *h.STRICT, "-O2", "-fPIC", "-shared", "-o", portable]
    portable_cmd += [C_DIR / f"{ROBOT}.c", C_DIR / f"{ROBOT}_batch.c", "-lm"]
    made, sanitized = h.make_bindings_libraries(
        C_DIR, h.ARM3, [("double", ()), ("double", tuple(SANITIZE))], also=(portable_cmd,)
    )
    return {"make": made, "portable": portable, "sanitized": sanitized}


@pytest.fixture(scope="module")
def make_bindings(libraries):
    return import_generated(h.GENERATED / "python" / f"{ROBOT}_c.py", "_make_bindings_arm3").load(libraries["make"])


@pytest.fixture(scope="module")
def portable_scalar(libraries):
    return h.load_build(h.module_spec(h.ARM3), C_DIR, libraries["portable"], "double", False)


def disassembly_by_function(lib) -> dict[str, str]:
    text = h.run(["objdump", "-d", "--no-show-raw-insn", lib]).stdout
    return {m.group(1): m.group(2) for m in re.finditer(r"^[0-9a-f]+ <([^>]+)>:\n(.*?)(?=\n\n|\Z)", text, re.S | re.M)}


@pytest.mark.parametrize("name", ["mass_matrix", "gravity_torque"])
def test_make_bindings_batch_loop_calls_vector_sin_cos(libraries, name):
    if not h.bindings_recipe(h.GENERATED, ROBOT).simd:
        pytest.skip(
            "make bindings builds the portable library on this host (BINDINGS_SIMD=0: not GCC on "
            "x86-64 glibc with libmvec)"
        )
    body = disassembly_by_function(libraries["make"]).get(f"{ROBOT}_{name}_batch")
    assert body is not None, f"{ROBOT}_{name}_batch not found in {libraries['make']}"
    calls = sorted(set(re.findall(r"call\s+[0-9a-f]+ <([^>]+)>", body)))
    vector_calls = [c for c in calls if re.fullmatch(r"_ZGV\w+_(sin|cos)@plt", c)]
    assert vector_calls, f"{ROBOT}_{name}_batch calls no libmvec sin/cos (loop not vectorised); its calls: {calls}"


@pytest.mark.parametrize("name", FUNCTIONS)
def test_make_bindings_batch_equals_portable_scalar_calls_on_hostile_inputs(make_bindings, portable_scalar, name):
    module = h.module_spec(h.ARM3)
    fn = next(f for f in module.functions if f.name == name)
    count = 2 * h.batch_chunk(C_DIR / f"{ROBOT}_batch.c", ROBOT) + 44  # two chunks and a partial one
    inputs = h.hostile_inputs(fn, module.n, h.seed_of(name), count)
    finite_in = h.finite_states(inputs)
    out = getattr(make_bindings, name)(*(inputs[a.name] for a in fn.inputs))
    got = list(out) if isinstance(out, tuple) else [out]
    expected = portable_scalar.call(fn, inputs, None)
    for arg, g, e in zip(fn.outputs, got, expected):
        g, e = g.reshape(count, -1), e.reshape(count, -1)
        nonfinite = ~np.isfinite(g) | ~np.isfinite(e)
        differ = np.flatnonzero(np.any(nonfinite & ~((g == e) | (np.isnan(g) & np.isnan(e))), axis=1))
        assert differ.size == 0, (
            f"{name} output {arg.name}: non-finite entries differ from the scalar calls in {differ.size} states; "
            f"state {differ[0]}: batch {g[differ[0]].tolist()}, scalar {e[differ[0]].tolist()}"
        )
        leaked = np.flatnonzero(finite_in & np.any(~np.isfinite(g), axis=1))
        assert leaked.size == 0, f"{name} output {arg.name}: finite inputs, non-finite output in states {leaked[:10]}"
        scale = np.max(np.where(np.isfinite(e), np.abs(e), 0.0), axis=1)
        diff = np.abs(np.where(nonfinite, 0.0, g) - np.where(nonfinite, 0.0, e))
        err = np.max(diff, axis=1) / np.where(scale > 0, scale, 1.0)
        i = int(np.argmax(err))
        j = int(np.argmax(diff[i]))
        assert err[i] <= h.RTOL_DOUBLE, (
            f"{name} output {arg.name}[{j}] ({arg.labels[j]}): batch differs from the scalar call by "
            f"{err[i]:.3g} normwise relative at state {i}: batch {g[i, j]!r}, scalar {e[i, j]!r}; "
            f"inputs { ({k: v[i].tolist() for k, v in inputs.items()}) }"
        )


def run_probe(lib, mode, env=None):
    proc = subprocess.run(
        [str(PYTHON), str(PROBE), str(lib), str(h.ARM3), str(h.GENERATED), mode],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert proc.returncode == 0, (
        f"probe ({mode}) failed with {proc.returncode}:\n{proc.stdout[-3000:]}\n{proc.stderr[-4000:]}"
    )
    assert "probe done: 0 failures" in proc.stdout, proc.stdout[-3000:]
    assert len(re.findall(r"^\w+: \d+ batch calls", proc.stdout, re.M)) == len(FUNCTIONS), proc.stdout[-3000:]
    return proc


def test_make_bindings_touch_nothing_outside_the_arrays_and_write_every_output_entry(libraries):
    """Arrays flush against inaccessible pages (both ends); outputs pre-filled with NaN."""
    run_probe(libraries["make"], "guard")


def test_sanitized_make_bindings_report_no_error_on_hostile_inputs(libraries):
    asan = h.run(["gcc", "-print-file-name=libasan.so"]).stdout.strip()
    env = {
        "PATH": "/usr/bin:/bin",
        "LD_PRELOAD": asan,
        "ASAN_OPTIONS": "detect_leaks=0:abort_on_error=0",
        "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1",
    }
    proc = run_probe(libraries["sanitized"], "exact", env)
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr, proc.stderr[-4000:]
