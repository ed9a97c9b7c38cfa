"""The spatial arms of tests/test_spatial_dynamics.py, generated once per session, and Pinocchio's answers.

- `ARMS`: the chains (URDF file and load_urdf arguments; Pinocchio reads the same file, locking the same
  joints with buildReducedModel at q = 0).
- `Bank`: generates every arm the session's tests ask for with derive.codegen.generate (in subprocesses,
  one at a time beside the rest of the suite, two when only spatial tests run) and builds its C with the
  project's strict flags (codegen_helpers.STRICT; -O2 in double, -O0 in float: OPT) as shared
  libraries: double and float, with and without <NAME>_FOLD_PARAMS.
- `Arm`: one generated arm: its numpy module, its C builds called through their batch entry points
  (<name>_<function>_batch, cffi, the cdef of api/<name>.json), seeded states, Pinocchio's model and
  its reference values at those states.

Run as a script (`python tests/spatial_helpers.py KEY OUT`) it generates and builds one arm into OUT.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
import zlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
for _p in (str(ROOT), str(TESTS)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import codegen_helpers as h  # noqa: E402
import urdf_helpers  # noqa: E402

N_STATES = 120  # seeded states per arm (>= 100)
PARALLEL = 2  # generations at once when the session holds only the spatial tests
BANK_MODULES = (
    "test_spatial_bindings",
    "test_spatial_control",
    "test_spatial_dynamics",
    "test_spatial_mujoco",
)  # the test modules sharing one Bank
GENERATION_TIMEOUT = 600  # s, per arm
DONE = "done.json"  # in an arm's folder: its build info (or error), written once its generation has ended

# key: (URDF path relative to example-robot-data's robots/ or None for urdf_helpers' own arms,
#       load_urdf keyword arguments). The z1 (Unitree, 6 joints) ends in a gripper joint: locked.
_Z1 = ("z1_description/urdf/z1.urdf", {"tip": "link06", "lock": ("jointGripper",)})
ARMS = ("panda", "ur5", "z1", "mixed4")


def arm_source(key: str) -> tuple[Path, dict]:
    """(URDF path, load_urdf keyword arguments); skips the calling test when the file is not installed."""
    if key == "z1":
        return urdf_helpers.example_robot(_Z1[0]), dict(_Z1[1])
    return urdf_helpers.arm(key)


def load_chain(key: str):
    from derive.urdf import load_urdf

    path, kwargs = arm_source(key)
    return load_urdf(path, **kwargs)


# ------------------------------------------------------------------ generation and builds

# build name: (real, fold); each a shared library of <name>.c and <name>_batch.c
BUILDS = {
    "c_double": ("double", False),
    "c_double_folded": ("double", True),
    "c_float": ("float", False),
    "c_float_folded": ("float", True),
}
# The double builds at -O2: the optimiser's own warnings (-Wmaybe-uninitialized, -Warray-bounds) and the
# code a user runs. The float builds at -O0: what they add is float's conversions and promotions, which the
# front end reports at any level, and the Panda's 4.4 MB panda.c takes 37 s at -O2 but seconds at -O0.
OPT = {"double": "-O2", "float": "-O0"}


# Arms whose bindings library the bank builds too (python -m derive.bindings's command, the SIMD build where
# this host has it), for tests/test_spatial_bindings.py: its compile runs beside the session's other tests.
BINDINGS_ARMS = ("mixed4",)


def build_command(c_dir: Path, name: str, out: Path, real: str, fold: bool) -> list:
    """gcc with the project's strict flags (-Werror: a warning fails the build), OPT[real], as a shared library."""
    flags = [*h.STRICT, OPT[real], *h.build_flags(name.upper(), real, fold)]
    return ["gcc", *flags, "-fPIC", "-shared", "-o", out, c_dir / f"{name}.c", c_dir / f"{name}_batch.c", "-lm"]


def generate_and_build(key: str, out: Path, mutate=None) -> dict:
    """Generate the arm into out (derive.codegen.generate, force=True), then compile every build.
    Returns {"name", "seconds", "builds": {build: {"ok", "path", "log"}}}; written to out/build.json."""
    from derive.codegen.generate import generate

    chain = load_chain(key)
    if mutate is not None:
        chain = mutate(chain)
    t0 = time.perf_counter()
    generate(chain, out, force=True)
    t_gen = time.perf_counter() - t0
    c_dir = out / "c"
    jobs = []
    for build, (real, fold) in BUILDS.items():
        lib = out / "build" / f"lib{chain.name}_{build}.so"
        jobs.append((build, lib, build_command(c_dir, chain.name, lib, real, fold)))
    if key in BINDINGS_ARMS and h.bindings_recipe(out, chain.name).simd:
        lib = out / "build" / f"lib{chain.name}_bindings.so"
        jobs.append(("bindings", lib, h.bindings_command(c_dir, chain.name, lib)))
    builds = {}
    for build, lib, command in jobs:
        lib.parent.mkdir(parents=True, exist_ok=True)
        cmd = [str(x) for x in command]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        ok = proc.returncode == 0 and not proc.stderr.strip()  # -Werror; any other diagnostic fails too
        log = " ".join(cmd) + ("" if ok else f"\nexit {proc.returncode}\n{proc.stderr[:4000]}")
        builds[build] = {"ok": ok, "path": str(lib), "log": log}
    info = {"name": chain.name, "generate_seconds": t_gen, "total_seconds": time.perf_counter() - t0, "builds": builds}
    (out / "build.json").write_text(json.dumps(info, indent=1), encoding="utf-8")
    return info


class Bank:
    """Generates arms in subprocesses, `parallel` at once, in the order given (an arm asked for moves to
    the front). A background thread keeps them going from the start of the session, so the generation
    overlaps the rest of the suite instead of stalling the first spatial test.

    Under pytest-xdist every worker's Bank has the same root: an arm is generated by the worker whose Bank
    claims it first (os.mkdir of its folder, atomic), and the others wait for that worker's DONE file."""

    def __init__(self, root: Path, order: list[str], parallel: int = PARALLEL, shared: bool = False):
        self.root, self.parallel, self.shared = root, parallel, shared
        self.root.mkdir(parents=True, exist_ok=True)
        self.pending = list(dict.fromkeys(order))
        self.running: dict[str, tuple[subprocess.Popen, Path, float]] = {}
        self.foreign: dict[str, float] = {}  # claimed by another worker's Bank: key -> when first seen
        self.done: dict[str, dict] = {}
        self.arms: dict[str, Arm] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._pump = threading.Thread(target=self._run, name="spatial-bank", daemon=True)
        self._pump.start()

    def _run(self):
        while not self._stop.is_set():
            with self._lock:
                self._reap()
                self._start()
                if not self.pending and not self.running and not self.foreign:
                    return
            self._stop.wait(0.2)

    def _start(self):
        while self.pending and len(self.running) < self.parallel:
            key = self.pending.pop(0)
            out = self.root / key
            try:
                out.mkdir()
            except FileExistsError:  # another worker's Bank generates it
                self.foreign.setdefault(key, time.monotonic())
                continue
            log = open(out / "generate.log", "w", encoding="utf-8")  # noqa: SIM115 (closed with the process)
            proc = subprocess.Popen(
                [sys.executable, str(Path(__file__)), key, str(out)], cwd=ROOT, stdout=log, stderr=subprocess.STDOUT
            )
            self.running[key] = (proc, out, time.monotonic())

    def _reap(self):
        for key, (proc, out, t0) in list(self.running.items()):
            if proc.poll() is None and time.monotonic() - t0 < GENERATION_TIMEOUT:
                continue
            if proc.poll() is None:
                proc.kill()
                proc.wait()
            del self.running[key]
            if proc.returncode == 0:
                info = json.loads((out / "build.json").read_text(encoding="utf-8"))
            else:
                text = (out / "generate.log").read_text(encoding="utf-8")
                info = {"error": f"generation of {key} failed ({proc.returncode}):\n{text[-4000:]}"}
            self.done[key] = info
            staged = out / f"{DONE}.tmp"
            staged.write_text(json.dumps(info), encoding="utf-8")
            staged.replace(out / DONE)  # whole, for a Bank that waits on it
        for key, t0 in list(self.foreign.items()):
            done = self.root / key / DONE
            if done.is_file():
                self.done[key] = json.loads(done.read_text(encoding="utf-8"))
            elif time.monotonic() - t0 > 2 * GENERATION_TIMEOUT:
                self.done[key] = {
                    "error": f"{key}: claimed by another worker, no {done} after {2 * GENERATION_TIMEOUT} s"
                }
            else:
                continue
            del self.foreign[key]

    def get(self, key: str) -> tuple[Path, dict]:
        """(folder, build info) of one arm, generated now if it was not asked for yet."""
        while True:
            with self._lock:
                if key not in self.done and key not in self.running and key not in self.foreign:
                    if key in self.pending:  # asked for now: first in line
                        self.pending.remove(key)
                    self.pending.insert(0, key)
                self._reap()
                self._start()
                if key in self.done:
                    return self.root / key, self.done[key]
            time.sleep(0.05)

    @classmethod
    def for_session(cls, session, tmp_path_factory) -> Bank:
        """The arms the collected tests of BANK_MODULES ask for (their "key" parameter), in the order of ARMS
        (the Panda first: the firmware and simulator tests, collected earlier, wait on it); an arm whose URDF
        is not installed is left out (its tests skip). Under pytest-xdist the workers' Banks share one root
        in the run's base folder, so each arm is generated once for all of them."""
        import os

        import pytest

        shared = "PYTEST_XDIST_WORKER" in os.environ
        root = tmp_path_factory.getbasetemp().parent / "spatial" if shared else tmp_path_factory.mktemp("spatial")

        order = []
        for item in session.items:
            spec = getattr(item, "callspec", None)
            module = getattr(item, "module", None)
            if spec is None or module is None or module.__name__ not in BANK_MODULES:
                continue
            key = spec.params.get("key")
            if key in ARMS and key not in order:
                try:
                    arm_source(key)
                except pytest.skip.Exception:  # not installed
                    continue
                order.append(key)
        order.sort(key=ARMS.index)
        # with other tests in the session, one core stays theirs: the bank overlaps them, one arm at a time
        others = any(getattr(getattr(i, "module", None), "__name__", None) not in BANK_MODULES for i in session.items)
        return cls(root, order, parallel=1 if others else PARALLEL, shared=shared)

    def arm(self, key: str) -> Arm:
        """The generated arm (one Arm per key and session); fails the calling test if generation failed."""
        if key not in self.arms:
            path, _ = arm_source(key)
            folder, info = self.get(key)
            if "error" in info:
                import pytest

                pytest.fail(info["error"])
            self.arms[key] = Arm(key, folder, info, load_chain(key), path)
        return self.arms[key]

    def close(self):
        """Stops; a generation still running is killed, or, when another worker may wait on it (a shared
        root, under pytest-xdist), left to finish and write its DONE file."""
        self._stop.set()
        self._pump.join()
        with self._lock:
            self.pending.clear()
            if self.shared:
                while self.running:
                    self._reap()
                    time.sleep(0.2)
            for proc, _, _ in self.running.values():
                proc.kill()
                proc.wait()
            self.running.clear()


# ------------------------------------------------------------------ calling the generated C


class CLibrary:
    """One shared-library build, called through the batch entry points (one C call per batch)."""

    def __init__(self, folder: Path, manifest: dict, lib_path: Path, real: str, fold: bool):
        import cffi

        self.manifest, self.real, self.fold = manifest, real, fold
        self.name = manifest["robot"]
        self.ffi = cffi.FFI()
        self.ffi.cdef(manifest["cdef"].replace("{REAL}", real))
        self.lib = self.ffi.dlopen(str(lib_path))
        self.functions = {f["name"]: f for f in manifest["functions"]}
        self.dtype = np.float64 if real == "double" else np.float32
        self._params = self.ffi.new(f"{self.name}_params *")
        getattr(self.lib, manifest["c"]["params_default"])(self._params)

    def __getattr__(self, function: str):
        if function.startswith("_") or function not in self.__dict__.get("functions", {}):
            raise AttributeError(function)
        return lambda *inputs: self.call(function, *inputs)

    def call(self, function: str, *inputs):
        """Same shapes as the numpy module: inputs (..., *core), outputs (..., *core); one tuple or array."""
        spec = self.functions[function]
        ffi, real = self.ffi, f"{self.name}_real[]"
        cores = [tuple(a["shape"]) for a in spec["inputs"]]
        arrays = [np.asarray(x, dtype=np.float64) for x in inputs]
        batch = np.broadcast_shapes(*(a.shape[: a.ndim - len(c)] for a, c in zip(arrays, cores)))
        count = int(np.prod(batch))
        flat = [
            np.ascontiguousarray(np.broadcast_to(a, (*batch, *c)).reshape(count, *c), dtype=self.dtype)
            for a, c in zip(arrays, cores)
        ]
        params = ffi.NULL if self.fold else self._params
        if spec["uses_state"]:  # the observer: its state fields travel in one <name>_observer_state per state
            return self._call_with_state(spec, batch, count, flat, params)
        outs = [np.empty((count, *a["shape"]), dtype=self.dtype) for a in spec["outputs"]]
        getattr(self.lib, spec["batch"])(
            count, *(ffi.from_buffer(real, a) for a in flat), params, *(ffi.from_buffer(real, o) for o in outs)
        )
        results = tuple(o.astype(np.float64).reshape(*batch, *a["shape"]) for o, a in zip(outs, spec["outputs"]))
        return results if len(results) > 1 else results[0]

    def _call_with_state(self, spec, batch, count, flat, params):
        """A function on the observer state: in_state inputs fill the structs, in_state outputs are read back."""
        ffi, real = self.ffi, f"{self.name}_real[]"
        fields = [(f["name"], f["count"]) for f in self.manifest["observer_state"]]
        width = sum(c for _, c in fields)
        states = ffi.new(f"{self.name}_observer_state[]", count)
        assert ffi.sizeof(states) == count * width * np.dtype(self.dtype).itemsize, "observer state has padding"
        view = np.frombuffer(ffi.buffer(states), dtype=self.dtype).reshape(count, width)
        offsets = dict(zip((n for n, _ in fields), np.cumsum([0] + [c for _, c in fields])))
        plain = []
        for a, x in zip(spec["inputs"], flat):
            if a["in_state"]:
                view[:, offsets[a["name"]] : offsets[a["name"]] + a["size"]] = x.reshape(count, -1)
            else:
                plain.append(x)
        getattr(self.lib, spec["batch"])(count, *(ffi.from_buffer(real, a) for a in plain), params, states)
        results = tuple(
            view[:, offsets[a["name"]] : offsets[a["name"]] + a["size"]].astype(np.float64).reshape(*batch, *a["shape"])
            for a in spec["outputs"]
        )
        return results if len(results) > 1 else results[0]


# ------------------------------------------------------------------ Pinocchio


class PinocchioArm:
    """The same URDF in Pinocchio: the chain's joints (others locked at 0 by buildReducedModel), the tip frame."""

    def __init__(self, path: Path, chain):
        import pinocchio as pin

        self.pin = pin
        full = pin.buildModelFromUrdf(str(path))
        locked = [full.getJointId(name) for name in chain.locked]
        if any(j >= full.njoints for j in locked):
            raise AssertionError(f"Pinocchio does not know a locked joint of {list(chain.locked)}")
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        self.data = self.model.createData()
        names = list(self.model.names)[1:]
        if names != [j.name for j in chain.joints]:
            raise AssertionError(f"Pinocchio's joints {names} are not the chain's {[j.name for j in chain.joints]}")
        self.frame = self.model.getFrameId(chain.tip, pin.FrameType.BODY)
        if self.frame >= self.model.nframes:
            raise AssertionError(f"Pinocchio has no body frame {chain.tip!r}")
        g = np.asarray(self.model.gravity.linear)
        if not np.allclose(g, [0, 0, -float(chain.gravity)], atol=1e-15):
            raise AssertionError(f"Pinocchio's gravity {g} is not the chain's (0, 0, -{float(chain.gravity)})")

    def configuration(self, theta: np.ndarray) -> np.ndarray:
        """Pinocchio's q from joint angles: (cos, sin) for unbounded (continuous) joints."""
        q = []
        for i in range(1, self.model.njoints):
            joint = self.model.joints[i]
            x = theta[joint.idx_v]
            q.extend([np.cos(x), np.sin(x)] if joint.nq == 2 else [x])
        return np.array(q)

    def state(self, q, dq, ddq, tau) -> dict[str, np.ndarray]:
        """Every reference quantity at one state (our names and layouts)."""
        pin, model, data, fid = self.pin, self.model, self.data, self.frame
        lwa, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
        qp = self.configuration(q)
        out = {}
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        out["position"] = data.oMf[fid].translation.copy()
        out["R"] = data.oMf[fid].rotation.copy()
        xyzw = pin.Quaternion(out["R"]).coeffs()  # Eigen's order (x, y, z, w)
        quat = np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
        out["quat"] = quat if quat[0] >= 0 else -quat  # of +-q, the one with w >= 0 (ours)
        pin.computeJointJacobians(model, data, qp)
        pin.updateFramePlacements(model, data)
        out["J"] = pin.getFrameJacobian(model, data, fid, lwa).copy()
        out["J_tool"] = pin.getFrameJacobian(model, data, fid, local).copy()
        pin.computeJointJacobiansTimeVariation(model, data, qp, dq)
        pin.updateFramePlacements(model, data)
        out["Jdot"] = pin.getFrameJacobianTimeVariation(model, data, fid, lwa).copy()
        pin.forwardKinematics(model, data, qp, dq, 0 * dq)
        pin.updateFramePlacements(model, data)
        a = pin.getFrameClassicalAcceleration(model, data, fid, lwa)
        out["Jdot_dq"] = np.r_[a.linear, a.angular]
        m = np.triu(pin.crba(model, data, qp))
        out["M"] = m + m.T - np.diag(np.diag(m))
        out["C"] = pin.computeCoriolisMatrix(model, data, qp, dq).copy()
        out["g"] = pin.computeGeneralizedGravity(model, data, qp).copy()
        out["c"] = pin.nonLinearEffects(model, data, qp, dq) - out["g"]
        out["tau"] = pin.rnea(model, data, qp, dq, ddq).copy()
        out["ddq"] = pin.aba(model, data, qp, dq, tau).copy()
        out["momentum"] = out["M"] @ dq
        return out

    def energy(self, q, dq) -> float:
        """Kinetic plus potential energy (Pinocchio's computeKineticEnergy, computePotentialEnergy)."""
        pin, qp = self.pin, self.configuration(q)
        return pin.computeKineticEnergy(self.model, self.data, qp, dq) + pin.computePotentialEnergy(
            self.model, self.data, qp
        )


# ------------------------------------------------------------------ integrating


def rk4_step(acceleration, q, dq, dt: float):
    """One classical RK4 step of (q, dq) with ddq = acceleration(q, dq) (batched rows)."""
    k1q, k1v = dq, acceleration(q, dq)
    k2q, k2v = dq + dt / 2 * k1v, acceleration(q + dt / 2 * k1q, dq + dt / 2 * k1v)
    k3q, k3v = dq + dt / 2 * k2v, acceleration(q + dt / 2 * k2q, dq + dt / 2 * k2v)
    k4q, k4v = dq + dt * k3v, acceleration(q + dt * k3q, dq + dt * k3v)
    return q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q), dq + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)


# ------------------------------------------------------------------ comparing


def _per_state(a) -> np.ndarray:
    a = np.asarray(a)
    return a.reshape(a.shape[0], -1)


def assert_close(what: str, got, expected, tol: float, states=None, scale=None) -> float:
    """Per state: max |got - expected| <= tol * max(1, |scale|_inf) (scale defaults to expected).
    Names the worst state and entry otherwise; returns the worst scaled error."""
    g, e = _per_state(got), _per_state(expected)
    s = _per_state(expected if scale is None else scale)
    assert g.shape == e.shape, f"{what}: shape {np.shape(got)}, expected {np.shape(expected)}"
    diff = np.abs(g - e)
    norm = np.maximum(1.0, np.abs(s).max(axis=1))
    err = np.where(np.isfinite(diff), diff, np.inf).max(axis=1) / norm
    bad = np.flatnonzero(~(err <= tol))
    if bad.size:
        i = int(bad[np.argmax(err[bad])])
        j = int(np.argmax(np.where(np.isfinite(diff[i]), diff[i], np.inf)))
        detail = ""
        if states is not None:
            detail = "; state " + ", ".join(f"{k}={np.round(v[i], 4).tolist()}" for k, v in states.items())
        raise AssertionError(
            f"{what}: {bad.size} of {len(err)} states differ by more than {tol:g} x max(1, |value|); worst state "
            f"{i}, entry {np.unravel_index(j, np.shape(expected)[1:])}: got {g[i, j]!r}, expected {e[i, j]!r} "
            f"(scaled error {err[i]:.3g}){detail}"
        )
    return float(err.max())


# ------------------------------------------------------------------ one arm


def seed_of(key: str) -> int:
    return zlib.crc32(key.encode())


def sample_states(chain, seed: int, count: int = N_STATES) -> dict[str, np.ndarray]:
    """q uniform within each joint's limits (+-pi where none are given), dq, ddq, tau ~ U(-2, 2);
    state 0 has q = 0 (the URDF's zero pose, often singular)."""
    rng = np.random.default_rng(seed)
    lo = np.array([float(j.lower) if j.lower is not None else -np.pi for j in chain.joints])
    hi = np.array([float(j.upper) if j.upper is not None else np.pi for j in chain.joints])
    n = chain.dof
    q = rng.uniform(lo, hi, (count, n))
    q[0] = np.clip(0.0, lo, hi)
    return {"q": q, **{k: rng.uniform(-2.0, 2.0, (count, n)) for k in ("dq", "ddq", "tau")}}


# our quantity: (function, output index, inputs)
QUANTITIES = {
    "position": ("fk", 0, ("q",)),
    "R": ("fk", 1, ("q",)),
    "quat": ("fk_quaternion", 1, ("q",)),
    "J": ("jacobian", None, ("q",)),
    "J_tool": ("jacobian_tool", None, ("q",)),
    "Jdot": ("jacobian_dot", None, ("q", "dq")),
    "Jdot_dq": ("jacobian_dot_times_dq", None, ("q", "dq")),
    "M": ("mass_matrix", None, ("q",)),
    "C": ("coriolis_matrix", None, ("q", "dq")),
    "c": ("coriolis_torque", None, ("q", "dq")),
    "g": ("gravity_torque", None, ("q",)),
    "tau": ("inverse_dynamics", None, ("q", "dq", "ddq")),
    "ddq": ("forward_dynamics", None, ("q", "dq", "tau")),
    "momentum": ("momentum", None, ("q", "dq")),
}


@dataclass
class Arm:
    key: str
    folder: Path
    info: dict
    chain: object
    path: Path
    _libs: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.info["name"]

    @property
    def n(self) -> int:
        return self.chain.dof

    @cached_property
    def manifest(self) -> dict:
        return json.loads((self.folder / "api" / f"{self.name}.json").read_text(encoding="utf-8"))

    @cached_property
    def numpy(self):
        from armgen.modules import import_generated

        return import_generated(self.folder / "python" / f"{self.name}.py", f"_spatial_{self.key}_numpy")

    def build(self, build: str) -> dict:
        return self.info["builds"][build]

    def target(self, target: str):
        """'numpy' or a shared-library build of BUILDS; raises AssertionError with the compiler's output."""
        if target == "numpy":
            return self.numpy
        if target not in self._libs:
            b = self.build(target)
            if not b["ok"]:
                first = [line for line in b["log"].splitlines() if "error" in line or "warning" in line][:2]
                raise AssertionError(
                    f"{self.key}: the {target} build failed (test_c_builds_warning_free shows the log): "
                    + " | ".join(first)
                )
            real, fold = BUILDS[target]
            self._libs[target] = CLibrary(self.folder, self.manifest, Path(b["path"]), real, fold)
        return self._libs[target]

    @cached_property
    def states(self) -> dict[str, np.ndarray]:
        return sample_states(self.chain, seed_of(self.key))

    @cached_property
    def pinocchio(self) -> PinocchioArm:
        return PinocchioArm(self.path, self.chain)

    @cached_property
    def reference(self) -> dict[str, np.ndarray]:
        """Pinocchio's quantities at every state: {quantity: (N_STATES, *shape)}."""
        s = self.states
        rows = [self.pinocchio.state(*(s[k][i] for k in ("q", "dq", "ddq", "tau"))) for i in range(len(s["q"]))]
        return {k: np.array([r[k] for r in rows]) for k in rows[0]}

    def ours(self, target: str, quantity: str) -> np.ndarray:
        function, index, inputs = QUANTITIES[quantity]
        out = getattr(self.target(target), function)(*(self.states[k] for k in inputs))
        return out[index] if index is not None else out


def _main(argv):
    key, out = argv[1], Path(argv[2])
    info = generate_and_build(key, out)
    failed = [b for b, r in info["builds"].items() if not r["ok"]]
    print(
        f"{key}: generated in {info['generate_seconds']:.1f} s, built in "
        f"{info['total_seconds'] - info['generate_seconds']:.1f} s; failed builds: {failed or 'none'}"
    )


if __name__ == "__main__":
    _main(sys.argv)
