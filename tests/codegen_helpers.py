"""Helpers shared by the code-generation tests: compiling the generated C,
loading builds through cffi, seeded inputs per function, the SymPy oracle and
an assertion that names the differing entry.

The oracle evaluates the derivation's own SymPy expressions (before CSE, chain
rewrite or printing) with mpmath at 30 digits, so every target is compared
against an independent code path.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import zlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import mpmath
import numpy as np
import sympy as sp

from armgen.modules import import_generated
from derive import bindings as bindings_builder
from derive import derive_model, load_robot
from derive.codegen.spec import FunctionSpec, ModuleSpec, build_spec

ROOT = Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
ARM3 = ROOT / "robots" / "planar3.yaml"
ARM4 = ROOT / "robots" / "planar4.yaml"

STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Wdouble-promotion", "-Wshadow", "-Werror"]
N_STATES = 200
RTOL_DOUBLE = 1e-12
RTOL_FLOAT = 1e-5
ORACLE_DIGITS = 30


@cache
def module_spec(robot_file: Path) -> ModuleSpec:
    robot = load_robot(robot_file)
    return build_spec(derive_model(robot.dof), robot)


def have(compiler: str) -> bool:
    return shutil.which(compiler) is not None


def run(cmd, **kw) -> subprocess.CompletedProcess:
    """Run a command; on failure raise with its full output (the compiler's message)."""
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        raise AssertionError(
            f"command failed ({proc.returncode}): {' '.join(map(str, cmd))}\n{proc.stdout}\n{proc.stderr}"
        )
    return proc


def build_flags(macro: str, real: str, fold: bool) -> list[str]:
    flags = [f"-D{macro}_REAL={real}"]
    if fold:
        flags.append(f"-D{macro}_FOLD_PARAMS")
    return flags


def shared_library_job(sources, lib: Path, robot: str, real: str, fold: bool) -> list:
    """The gcc command (strict warnings, -O2) that links sources into the shared library lib."""
    return [
        "gcc",
        *STRICT,
        "-O2",
        "-fPIC",
        "-shared",
        *build_flags(robot.upper(), real, fold),
        "-o",
        lib,
        *sources,
        "-lm",
    ]


def compile_shared(c_dir: Path, robot: str, out: Path, real="double", fold=False, cc="gcc") -> Path:
    """The generated C (+ batch entry points) as a shared library, strict warnings on."""
    out.parent.mkdir(parents=True, exist_ok=True)
    sources = [c_dir / f"{robot}.c", c_dir / f"{robot}_batch.c"]
    run([cc, *STRICT, "-O2", "-fPIC", "-shared", *build_flags(robot.upper(), real, fold), "-o", out, *sources, "-lm"])
    return out


def api_manifest(folder: Path, robot: str) -> dict:
    """The robot's API manifest, folder/api/<robot>.json."""
    return json.loads((Path(folder) / "api" / f"{robot}.json").read_text(encoding="utf-8"))


def bindings_recipe(folder: Path, robot: str) -> bindings_builder.Recipe:
    """How `make bindings` (python -m derive.bindings) builds the library of folder's robot on this host."""
    return bindings_builder.recipe(api_manifest(folder, robot))


def bindings_command(c_dir: Path, robot: str, out: Path, real: str = "double", extra=()) -> list:
    """The compiler command of `make bindings` for the generated C in c_dir, output to out."""
    folder = Path(c_dir).parent
    api = api_manifest(folder, robot)
    return bindings_builder.command(bindings_builder.recipe(api), folder, out, api, real, extra)


def built_files(folder: Path) -> set[str]:
    """What `make bindings` built into folder (owners bindings-*: the libraries and their manifests), relative
    paths: compiled, not generated, so the byte-for-byte comparisons of a generated folder leave them out."""
    from armgen.output import META, read_manifests

    return {
        rel
        for owner, files in read_manifests(folder).items()
        if owner.startswith("bindings-")
        for rel in [*files, f"{META}/{owner}.json"]
    }


_MAKE_BINDINGS_BUILDS: dict = {}


def make_bindings_library(c_dir: Path, robot_file: Path, real: str = "double", extra: tuple = ()) -> Path:
    """The library `make bindings` would build from c_dir, compiled once per process
    (several test modules use it) into a temporary folder removed at exit."""
    return make_bindings_libraries(c_dir, robot_file, [(real, tuple(extra))])[0]


def make_bindings_libraries(c_dir: Path, robot_file: Path, builds, also: tuple = ()) -> list[Path]:
    """make_bindings_library for each (real, extra) of builds; those not built yet, and the compiler
    commands of ``also``, are compiled together, two at a time (compile_all)."""
    import atexit
    import tempfile

    robot = module_spec(robot_file).robot
    keys = [(Path(c_dir).resolve(), robot, real, tuple(extra)) for real, extra in builds]
    jobs, new = list(also), {}
    for key in dict.fromkeys(keys):
        if key not in _MAKE_BINDINGS_BUILDS:
            folder = Path(tempfile.mkdtemp(prefix="make_bindings-"))
            atexit.register(shutil.rmtree, folder, True)
            new[key] = lib = folder / f"lib{robot}_{key[2]}.so"
            jobs.append(bindings_command(c_dir, robot, lib, key[2], key[3]))
    compile_all(jobs)
    _MAKE_BINDINGS_BUILDS.update(new)
    return [_MAKE_BINDINGS_BUILDS[key] for key in keys]


def batch_chunk(batch_c: Path, robot: str) -> int:
    """The SIMD path's default chunk size, <ROBOT>_BATCH_CHUNK in <robot>_batch.c."""
    m = re.search(rf"#define {robot.upper()}_BATCH_CHUNK (\d+)", batch_c.read_text(encoding="utf-8"))
    if not m:
        raise AssertionError(f"{batch_c}: no #define {robot.upper()}_BATCH_CHUNK")
    return int(m.group(1))


def manifest_cdef(c_dir: Path, robot: str, real: str) -> str:
    """The cffi declarations of the generated C: the manifest's "cdef" (api/<robot>.json beside c/), which
    the bindings use too; test_codegen_cdef.py checks it against the header itself."""
    return api_manifest(Path(c_dir).parent, robot)["cdef"].replace("{REAL}", real)


# ------------------------------------------------------------------ inputs

# Ranges of the random inputs, by argument name; gains are full (non-symmetric)
# matrices so that a transposed layout shows up.
RANGES = {
    "q": (-np.pi, np.pi),
    "dq": (-2.0, 2.0),
    "tau": (-10.0, 10.0),
    "q_d": (-np.pi, np.pi),
    "K_p": (-40.0, 40.0),
    "K_d": (-10.0, 10.0),
    "x_d": (-1.0, 1.0),
    "K": (-60.0, 60.0),
    "D": (-20.0, 20.0),
    "D_null": (-5.0, 5.0),
    "k_s": (0.0, 2.0),
    "m_threshold": (0.0, 0.15),
    "eps": (1e-3, 1e-1),
    "lam": (0.05, 0.5),
    "b": (0.0, 3.0),
    "K_I": (-10.0, 10.0),
    "dt": (1e-4, 1e-2),
    "sigma": (-5.0, 5.0),
    "tau_hat": (-5.0, 5.0),
    "ddq": (-10.0, 10.0),
    "theta": (-5.0, 5.0),
}
SINGULAR_FRACTION = 0.1  # states with q2 and/or q3 at 0 or pi: stretched, folded


def sample_inputs(fn: FunctionSpec, n: int, seed: int, count: int = N_STATES) -> dict[str, np.ndarray]:
    """Seeded inputs of one function: {name: array of shape (count, *shape)}."""
    rng = np.random.default_rng(seed)
    out = {}
    for arg in fn.inputs:
        lo, hi = RANGES[arg.name]
        out[arg.name] = rng.uniform(lo, hi, (count, *arg.shape))
    if "q" in out:
        q = out["q"]
        k = int(count * SINGULAR_FRACTION)
        choices = np.array([0.0, np.pi, -np.pi])
        for i in range(k):
            joints = [1] if i % 3 == 0 else [2] if i % 3 == 1 else [1, 2]
            for j in joints:
                if j < n:
                    q[i, j] = choices[(i // 3) % 3]
    return out


HUGE_ANGLE = 1e30
HOSTILE_PERIOD = 8  # by state index i: i % 8 == 3 huge angles, == 5 a NaN, == 6 an Inf


def hostile_inputs(fn: FunctionSpec, n: int, seed: int, count: int) -> dict[str, np.ndarray]:
    """sample_inputs (with its singular states), made hostile by poison_states."""
    out = sample_inputs(fn, n, seed, count)
    return poison_states(out, [(arg.name, max(arg.size, 1)) for arg in fn.inputs], np.ones(n, bool), seed)


def poison_states(
    out: dict[str, np.ndarray], sizes: list[tuple[str, int]], revolute: np.ndarray, seed: int
) -> dict[str, np.ndarray]:
    """Inputs out ({name: (count, *shape)}, entries per input in sizes) made hostile in place: by state
    index i, i % 8 == 3 has every revolute joint's angle at +-[0.5, 1] x 1e30 (a prismatic joint keeps
    its value: 1e30 m is no state), i % 8 == 5 one input entry NaN and i % 8 == 6 one entry +-Inf; the
    poisoned entry rotates over every input entry."""
    count, n = next(iter(out.values())).shape[0], revolute.size
    entries = [(name, j) for name, size in sizes for j in range(size)]
    rng = np.random.default_rng(seed + 1)
    for i in range(count):
        kind = i % HOSTILE_PERIOD
        if kind == 3 and "q" in out:
            huge = rng.choice([-1.0, 1.0], n) * rng.uniform(0.5, 1.0, n) * HUGE_ANGLE
            out["q"][i] = np.where(revolute, huge, out["q"][i])
        elif kind in (5, 6):
            name, j = entries[(i // HOSTILE_PERIOD) % len(entries)]
            flat = out[name].reshape(count, -1)  # a view: writes land in out[name]
            flat[i, j] = np.nan if kind == 5 else rng.choice([-np.inf, np.inf])
    return out


def finite_states(inputs: dict[str, np.ndarray]) -> np.ndarray:
    """Per state: whether every input entry is finite."""
    count = next(iter(inputs.values())).shape[0]
    return np.all([np.all(np.isfinite(v.reshape(count, -1)), axis=1) for v in inputs.values()], axis=0)


def perturbed_params(module: ModuleSpec, seed: int) -> dict[sp.Symbol, float]:
    """Robot parameters scaled by random factors in [0.5, 1.5] (the com kept inside
    the link), rounded to float32 values so float builds receive them exactly."""
    rng = np.random.default_rng(seed)
    values = {}
    for f in module.params:
        values[f.symbol] = float(f.value) * float(rng.uniform(0.5, 1.5))
    for f in module.params:
        if f.group == "com":
            length = next(g for g in module.params if g.group == "length" and g.index == f.index)
            values[f.symbol] = min(values[f.symbol], values[length.symbol])
    return {k: float(np.float32(v)) for k, v in values.items()}


def params_tuple(module: ModuleSpec, values: dict) -> dict:
    """{group: list} for the generated Params / struct from symbol values."""
    groups: dict[str, list] = {}
    for f in module.params:
        if f.index is None:
            groups[f.group] = float(values[f.symbol])
        else:
            groups.setdefault(f.group, []).append(float(values[f.symbol]))
    return groups


# ------------------------------------------------------------------ oracle

UNIT_ROUNDOFF = {"double": 2.0**-53, "float": 2.0**-24}
_REALS = tuple(UNIT_ROUNDOFF)


class DagEvaluator:
    """Evaluates SymPy expressions with mpmath, once per distinct subexpression,
    together with a first-order running error bound.

    Written here rather than taken from lambdify so the oracle shares no code
    with the generator (no sympy.cse, no printer) and stays fast on the nested
    solves (a tree walk without memoisation is exponential there).

    Each node gives (value, bounds): bounds[r] * u_r bounds, to first order,
    the rounding error of evaluating that node's tree with unit roundoff u_r
    (double, float), inputs exact and constants rounded once: the standard
    running error analysis (Higham, ch. 3). Sums add their operands' bounds
    plus |sum|; products |a| B(b) + |b| B(a) + |ab|; 1/x gives B(x)/x^2 + |1/x|;
    sin a gives |cos a| B(a) + |sin a|. The bounds are plain floats: they
    only need to be right to a factor, the values to 30 digits.
    """

    def __init__(self, env: dict):
        self.env = env
        self.cache: dict = {}

    def __call__(self, e):
        hit = self.cache.get(e)
        if hit is not None:
            return hit
        out = self._eval(e)
        self.cache[e] = out
        return out

    def _eval(self, e):
        zero = (0.0, 0.0)
        if e.is_Symbol:
            return self.env[e], zero
        if e.is_Integer:
            return mpmath.mpf(e.p), zero
        if e.is_Rational or e.is_Float:
            v = mpmath.mpf(e.p) / e.q if e.is_Rational else mpmath.mpf(e)
            return v, (abs(float(v)),) * 2
        if e is sp.true or e is sp.false:
            return bool(e), zero
        if e.is_Add:
            parts = [self(a) for a in e.args]
            v = mpmath.fsum(p[0] for p in parts)
            extra = (len(parts) - 1) * abs(float(v))
            return v, tuple(sum(p[1][r] for p in parts) + extra for r in range(2))
        if e.is_Mul:
            v, b = mpmath.mpf(1), [0.0, 0.0]
            for a in e.args:
                av, ab = self(a)
                fv, fa = abs(float(v)), abs(float(av))
                b = [fv * ab[r] + fa * b[r] + fv * fa for r in range(2)]
                v = v * av
            return v, tuple(b)
        if e.is_Pow:
            (a, ba), exp = self(e.base), e.exp
            fa = abs(float(a))
            if exp.is_Integer:
                k = int(exp)
                v = a**k
                fv = abs(float(v))
                if k > 0:
                    return v, tuple(k * fa ** (k - 1) * ba[r] + (k - 1) * fv for r in range(2))
                return v, tuple(abs(k) * (fv / fa) * ba[r] + abs(k) * fv for r in range(2))
            if exp == sp.S.Half:
                v = mpmath.sqrt(a)
                fv = float(v)
                # sqrt is not Lipschitz at 0: |d sqrt| <= min(d / (2 sqrt a), sqrt d)
                out = []
                for r, real in enumerate(_REALS):
                    spread = ba[r] / (2 * fv) if fv > 0 else float("inf")
                    out.append(min(spread, (ba[r] / UNIT_ROUNDOFF[real]) ** 0.5) + fv)
                return v, tuple(out)
            ev, _ = self(exp)
            v = a**ev
            fv = abs(float(v))
            return v, tuple(abs(float(ev)) * fv / fa * ba[r] + fv for r in range(2))
        if isinstance(e, (sp.sin, sp.cos)):
            a, ba = self(e.args[0])
            v, dv = (mpmath.sin(a), mpmath.cos(a)) if isinstance(e, sp.sin) else (mpmath.cos(a), mpmath.sin(a))
            return v, tuple(abs(float(dv)) * ba[r] + abs(float(v)) for r in range(2))
        if isinstance(e, sp.Abs):
            a, ba = self(e.args[0])
            return abs(a), ba
        if isinstance(e, sp.Piecewise):
            for value, cond in e.args:
                if self(cond)[0]:
                    return self(value)
            raise ValueError(f"no Piecewise branch holds in {e}")
        if isinstance(e, sp.core.relational.Relational):
            lhs, rhs = self(e.lhs)[0], self(e.rhs)[0]
            return {
                "<": lhs < rhs,
                "<=": lhs <= rhs,
                ">": lhs > rhs,
                ">=": lhs >= rhs,
                "==": lhs == rhs,
                "!=": lhs != rhs,
            }[e.rel_op], zero
        raise TypeError(f"oracle cannot evaluate {type(e).__name__}: {e}")


@dataclass
class Reference:
    """Oracle values and rounding-error bounds (in units of u), per output."""

    values: list
    bounds: dict  # real -> list like values
    unit_roundoff: dict

    def for_real(self, real: str) -> Reference:
        return Reference(self.values, {real: self.bounds[real]}, {real: UNIT_ROUNDOFF[real]})


def oracle(robot_file: Path, fn: FunctionSpec, inputs: dict, params: dict) -> Reference:
    """The SymPy expressions at 30 digits: one (count, *shape) array per output."""
    module = module_spec(robot_file)
    count = next(iter(inputs.values())).shape[0]
    exprs = [sp.sympify(x) for arg in fn.outputs for x in arg.values]
    rows, bounds = [], {real: [] for real in _REALS}
    with mpmath.workdps(ORACLE_DIGITS):
        pvals = {p.symbol: mpmath.mpf(float(params[p.symbol])) for p in module.params}
        for i in range(count):
            env = dict(pvals)
            for arg in fn.inputs:
                for sym, x in zip(arg.values, np.ravel(inputs[arg.name][i])):
                    env[sym] = mpmath.mpf(float(x))
            ev = DagEvaluator(env)
            pairs = [ev(x) for x in exprs]
            rows.append([float(v) for v, _ in pairs])
            for r, real in enumerate(_REALS):
                bounds[real].append([b[r] for _, b in pairs])
    rows = np.array(rows, dtype=np.float64)

    def split(table):
        out, k = [], 0
        for arg in fn.outputs:
            size = max(arg.size, 1)
            out.append(table[:, k : k + size].reshape((count, *arg.shape)))
            k += size
        return out

    return Reference(
        split(rows), {real: split(np.array(b, dtype=np.float64)) for real, b in bounds.items()}, dict(UNIT_ROUNDOFF)
    )


ROUNDING_SLACK = 16  # the generated code evaluates a rewritten tree; allow this multiple of the bound


MAX_SHARE_ON_BOUND = 0.05  # states that may pass through the rounding bound instead of rtol


def assert_matches(
    target: str, fn: FunctionSpec, got: list, ref: Reference, inputs: dict, rtol: float, real: str = "double"
) -> None:
    """Each output array, state by state: normwise relative error <= rtol, or,
    where the computation itself is ill-conditioned (cancellation, a damped
    Gram matrix near a singularity), error <= ROUNDING_SLACK * u * bound with
    the oracle's running error bound; and at most MAX_SHARE_ON_BOUND of the
    states may need the bound (so a systematic error cannot hide behind it).
    Otherwise name the worst entry."""
    u = ref.unit_roundoff[real]
    for arg, g, r, b in zip(fn.outputs, got, ref.values, ref.bounds[real]):
        g = np.asarray(g, dtype=np.float64).reshape(r.shape)
        count = r.shape[0]
        flat_g, flat_r, flat_b = g.reshape(count, -1), r.reshape(count, -1), b.reshape(count, -1)
        norms = np.max(np.abs(flat_r), axis=1)
        diff = np.abs(flat_g - flat_r)
        relative_ok = np.max(diff, axis=1) <= rtol * norms
        bound_ok = np.all(diff <= ROUNDING_SLACK * u * flat_b, axis=1)
        ok = relative_ok | bound_ok
        bad = np.flatnonzero(~ok)
        if bad.size:
            err = np.max(diff, axis=1) / np.maximum(norms, 1e-300)
            i = int(bad[np.argmax(np.nan_to_num(err[bad], nan=np.inf))])
            finite = np.isfinite(flat_g[i])
            j = int(np.argmax(diff[i])) if np.all(finite) else int(np.flatnonzero(~finite)[0])
            state = {k: np.round(v[i], 6).tolist() for k, v in inputs.items()}
            raise AssertionError(
                f"{target}: {fn.name} output {arg.name}[{j}] ({arg.labels[j]}) differs in {bad.size} of {count} states; "
                f"worst state {i}: expected {flat_r[i, j]!r}, got {flat_g[i, j]!r} "
                f"(normwise relative error {err[i]:.3g} > {rtol:g}, and above {ROUNDING_SLACK} x the rounding bound "
                f"{u * flat_b[i, j]:.3g}); inputs {state}"
            )
        share = float(np.mean(~relative_ok))
        if share > MAX_SHARE_ON_BOUND:
            err = np.max(diff, axis=1) / np.maximum(norms, 1e-300)
            i = int(np.argmax(np.nan_to_num(err, nan=np.inf)))
            raise AssertionError(
                f"{target}: {fn.name} output {arg.name}: {share:.1%} of {count} states miss the {rtol:g} relative "
                f"tolerance (at most {MAX_SHARE_ON_BOUND:.0%} may pass through the rounding bound); worst state {i} "
                f"has normwise relative error {err[i]:.3g}"
            )


# ------------------------------------------------------------------ C through cffi


@dataclass
class CBuild:
    """One build of the generated C, callable function by function (scalar entry points)."""

    module: ModuleSpec
    real: str
    fold: bool
    ffi: object
    lib: object

    @property
    def dtype(self):
        return np.float64 if self.real == "double" else np.float32

    def params_struct(self, values: dict | None):
        p = self.ffi.new(f"{self.module.robot}_params *")
        getattr(self.lib, f"{self.module.robot}_params_default")(p)
        if values is not None:
            for f in self.module.params:
                if f.index is None:
                    setattr(p, f.group, float(values[f.symbol]))
                else:
                    getattr(p, f.group)[f.index] = float(values[f.symbol])
        return p

    def call(self, fn: FunctionSpec, inputs: dict, params: dict | None) -> list[np.ndarray]:
        """Evaluate fn state by state through the scalar C entry point."""
        robot, ffi = self.module.robot, self.ffi
        p = ffi.NULL if self.fold else self.params_struct(params)
        c_fn = getattr(self.lib, f"{robot}_{fn.name}")
        count = next(iter(inputs.values())).shape[0]
        outs = [np.empty((count, *arg.shape), dtype=np.float64) for arg in fn.outputs]
        for i in range(count):
            args, state = [], None
            for arg in fn.inputs:
                value = np.ravel(inputs[arg.name][i]).astype(self.dtype)
                if arg.in_state:
                    continue
                args.append(value.item() if arg.is_scalar else ffi.new(f"{robot}_real[]", value.tolist()))
            if fn.uses_state:
                state = ffi.new(f"{robot}_observer_state *")
                for arg in fn.inputs:
                    if arg.in_state:
                        getattr(state, arg.name)[0 : arg.size] = (
                            np.ravel(inputs[arg.name][i]).astype(self.dtype).tolist()
                        )
                c_fn(*args, p, state)
                for k, arg in enumerate(fn.outputs):
                    outs[k][i] = np.array(list(getattr(state, arg.name))).reshape(arg.shape)
            else:
                bufs = [ffi.new(f"{robot}_real[]", max(arg.size, 1)) for arg in fn.outputs]
                c_fn(*args, p, *bufs)
                for k, arg in enumerate(fn.outputs):
                    outs[k][i] = np.array(list(bufs[k])).reshape(arg.shape)
        return outs


def load_build(module: ModuleSpec, c_dir: Path, lib_path: Path, real: str, fold: bool) -> CBuild:
    import cffi

    ffi = cffi.FFI()
    ffi.cdef(manifest_cdef(c_dir, module.robot, real))
    return CBuild(module, real, fold, ffi, ffi.dlopen(str(lib_path)))


def as_float32(inputs: dict) -> dict:
    """Inputs rounded to float32 (the oracle then sees exactly what a float build sees)."""
    return {k: v.astype(np.float32).astype(np.float64) for k, v in inputs.items()}


def env_without_hashseed(seed: int) -> dict:
    env = dict(os.environ)
    env["PYTHONHASHSEED"] = str(seed)
    return env


# ------------------------------------------------------------------ every target

# "bindings" runs on the strict portable build; "make_bindings(_float)" on the
# library as `make bindings` builds it (the SIMD unity build where available).
TARGETS = (
    "numpy",
    "c_double",
    "c_double_folded",
    "c_float",
    "c_float_folded",
    "bindings",
    "make_bindings",
    "make_bindings_float",
    "casadi",
)
FLOAT_TARGETS = ("c_float", "c_float_folded", "make_bindings_float")
MAKE_BINDINGS = {"make_bindings": "double", "make_bindings_float": "float"}
FOLDED_TARGETS = ("c_double_folded", "c_float_folded")
BUILDS = {
    "c_double": ("double", False),
    "c_double_folded": ("double", True),
    "c_float": ("float", False),
    "c_float_folded": ("float", True),
}


def compile_all(jobs: list[list], parallel: int = 2) -> None:
    """Run compiler commands, at most ``parallel`` at once (the machine is shared)."""
    pending, running = list(jobs), []
    while pending or running:
        while pending and len(running) < parallel:
            cmd = pending.pop(0)
            running.append(
                (
                    cmd,
                    subprocess.Popen(
                        [str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
                    ),
                )
            )
        cmd, proc = running.pop(0)
        out, _ = proc.communicate()
        if proc.returncode != 0:
            for _, other in running:
                other.wait()
            raise AssertionError(f"command failed ({proc.returncode}): {' '.join(map(str, cmd))}\n{out}")


class TargetSet:
    """Every target of one generated folder, called the same way:
    evaluate(target, fn, inputs, params) -> one (count, *shape) array per output."""

    def __init__(self, robot_file: Path, out_dir: Path, build_dir: Path):
        self.robot_file = robot_file
        self.module = module_spec(robot_file)
        robot = self.module.robot
        self.out_dir = out_dir
        c_dir = out_dir / "c"
        sources = [c_dir / f"{robot}.c", c_dir / f"{robot}_batch.c"]
        jobs, libs = [], {}
        for target, (real, fold) in BUILDS.items():
            lib = build_dir / f"lib{robot}_{target}.so"
            jobs.append(shared_library_job(sources, lib, robot, real, fold))
            libs[target] = lib
        build_dir.mkdir(parents=True, exist_ok=True)
        compile_all(jobs)
        self.builds = {t: load_build(self.module, c_dir, libs[t], *BUILDS[t]) for t in BUILDS}
        self.numpy = import_generated(out_dir / "python" / f"{robot}.py", f"_gen_{robot}_numpy")
        bindings = import_generated(out_dir / "python" / f"{robot}_c.py", f"_gen_{robot}_bindings")
        self.bindings_module = bindings
        self.bindings = bindings.load(libs["c_double"])
        self.casadi_dir = out_dir / "casadi" / robot
        self._make_bindings = {}

    def make_bindings(self, real: str):
        """The bindings on the library as `make bindings` builds it; on first use every real of
        MAKE_BINDINGS is compiled, two at a time."""
        if real not in self._make_bindings:
            reals = list(dict.fromkeys([real, *MAKE_BINDINGS.values()]))
            libs = make_bindings_libraries(self.out_dir / "c", self.robot_file, [(r, ()) for r in reals])
            for r, lib in zip(reals, libs):
                self._make_bindings.setdefault(r, self.bindings_module.load(lib, r))
        return self._make_bindings[real]

    def evaluate(self, target: str, fn: FunctionSpec, inputs: dict, params: dict | None) -> list[np.ndarray]:
        """params None: the robot file's values (the only choice for folded builds)."""
        args = [inputs[arg.name] for arg in fn.inputs]
        if target in self.builds:
            return self.builds[target].call(fn, inputs, params)
        if target in ("numpy", "bindings") or target in MAKE_BINDINGS:
            mod = {"numpy": self.numpy, "bindings": self.bindings}.get(target) or self.make_bindings(
                MAKE_BINDINGS[target]
            )
            p = None if params is None else self.numpy.Params(**params_tuple(self.module, params))
            out = getattr(mod, fn.name)(*args, params=p)
            return list(out) if isinstance(out, tuple) else [out]
        if target == "casadi":
            import casadi

            f = casadi.Function.load(str(self.casadi_dir / f"{fn.name}.casadi"))
            values = params if params is not None else {p.symbol: p.value for p in self.module.params}
            pvec = [float(values[p.symbol]) for p in self.module.params]
            count = args[0].shape[0]
            # one call over the whole batch: CasADi's map, inputs as columns
            mapped = f.map(count)
            cols = []
            for arg, a in zip(fn.inputs, args):
                if len(arg.shape) == 2:
                    # (count, r, c) -> r x (c * count), blocks side by side
                    cols.append(np.concatenate(list(a), axis=1))
                else:
                    cols.append(a.reshape(count, -1).T)
            res = mapped(*cols, np.tile(np.array(pvec)[:, None], (1, count)))
            res = res if isinstance(res, (list, tuple)) else [res]
            outs = []
            for arg, r in zip(fn.outputs, res):
                r = np.array(r)
                if len(arg.shape) == 2:
                    rows, ncols = arg.shape
                    outs.append(np.stack([r[:, k * ncols : (k + 1) * ncols] for k in range(count)]))
                else:
                    outs.append(r.T.reshape((count, *arg.shape)))
            return outs
        raise KeyError(target)


# ------------------------------------------------------------------ one equality check

PARAM_SEED = 31


def seed_of(name: str) -> int:
    return zlib.crc32(name.encode())


@cache
def reference(robot_file, name: str, folded: bool):
    """(fn, inputs, params, oracle), cached across targets. Inputs are float32
    values, so the float builds see exactly what the oracle sees."""
    module = module_spec(robot_file)
    fn = next(f for f in module.functions if f.name == name)
    inputs = as_float32(sample_inputs(fn, module.n, seed_of(name)))
    params = None if folded else perturbed_params(module, PARAM_SEED)
    values = params if params is not None else {p.symbol: p.value for p in module.params}
    return fn, inputs, params, oracle(robot_file, fn, inputs, values)


def check_target(targets, robot_file, target: str, name: str) -> None:
    real = "float" if target in FLOAT_TARGETS else "double"
    fn, inputs, params, expected = reference(robot_file, name, target in FOLDED_TARGETS)
    got = targets.evaluate(target, fn, inputs, params)
    assert_matches(target, fn, got, expected, inputs, RTOL_FLOAT if real == "float" else RTOL_DOUBLE, real)
