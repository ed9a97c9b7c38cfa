"""make bench: every contender of issue 13's suite, one table, bench/results.json.

    .venv/bin/python benchmarks/bench.py [--symforce-python PY] [--states 16384] [--rounds 41] [--quick]

Rows (bench/README.md says what each measures and how to read it):
- C, per state, the report's arm (generated/c/arm3.*): M + C dq + g + J (and the pose), and forward dynamics.
  Our entries (params and folded builds, and -DARM3_VECTOR_TRIG=sleef and =mvec where the CPU has AVX2 and FMA),
  SymForce's generated C++ from a Lagrangian in its own API (benchmarks/codegen/symforce_model_terms.py, run
  under --symforce-python: make bench's build/bench/venv), CasADi's CodeGenerator on our saved functions,
  Pinocchio header-only. All built here with the same -O3 -march=native, linked into one program
  (benchmarks/suite/suite_main.c: checked against ours, then timed interleaved), and counted under valgrind
  (callgrind) for instructions per call.
- Simulation, per 1 ms step: our closed-loop RK4 step (benchmarks/sim/bench_step.py's method) against
  mujoco.rollout of the same arm's MJCF (tests/mujoco_oracle.py), RK4 and Euler.
- Derivation: python -m derive's stages for 3, 4, 5 links against sympy.physics.mechanics.LagrangesMethod
  (benchmarks/derive_benchmark.py --lagrange), a fresh interpreter per run.
- Spatial (issue 14), per state: the Panda's and the UR5's generated C (python -m derive from their URDFs)
  against Pinocchio C++ header-only, rnea / crba / aba / frame Jacobian / Coriolis matrix / gravity, and
  the generated Python (numpy module, cffi bindings) over a batch against a loop over Pinocchio's Python
  bindings (benchmarks/spatial/spatial_bench.py).
A row that fails its check is printed as FAIL and not timed, and the exit status is 1; a contender whose
toolchain is missing (no SymForce Python, no AVX2) is printed as skipped with the reason.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SUITE = ROOT / "benchmarks" / "suite"
GEN = ROOT / "generated"
BUILD = ROOT / "build" / "bench" / "suite"
CC = os.environ.get("CC", "gcc")
CXX = os.environ.get("CXX", "g++")
OPT = ["-O3", "-march=native"]
PIN_DEFS = [
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
]
# -D<ROBOT>_VECTOR_TRIG=<library> (docs/c_api.md): the library's link flags. Its builds are named
# <library>_params and <library>_folded; suite_main.c links them under -DBENCH_<LIBRARY>.
VECTOR_LIBRARIES = {"sleef": ["-lsleef"], "mvec": ["-lmvec"]}
BUILDS = {"params": [], "folded": ["-DARM3_FOLD_PARAMS"]}  # our builds of generated/c/arm3.c: name -> flags
BUILD_LABEL = {"params": "params", "folded": "folded"}
for _lib in VECTOR_LIBRARIES:
    BUILDS[f"{_lib}_params"] = [f"-DARM3_VECTOR_TRIG={_lib}"]
    BUILDS[f"{_lib}_folded"] = ["-DARM3_FOLD_PARAMS", f"-DARM3_VECTOR_TRIG={_lib}"]
    BUILD_LABEL[f"{_lib}_params"] = f"params, VECTOR_TRIG={_lib}"
    BUILD_LABEL[f"{_lib}_folded"] = f"folded, VECTOR_TRIG={_lib}"


def vector_library(build: str) -> str | None:
    """The vector trig library of one of our builds' names (None for the scalar builds)."""
    lib = build.split("_", 1)[0]
    return lib if lib in VECTOR_LIBRARIES else None


# What each row computes, by the id suite_main.c prints: (contender, computes).
MT = "pose, J, M, C dq, g from q, dq"
ROWS = {
    "ours.model_terms": ("ours: arm3_model_terms", MT + " (one call, one sincos per joint)"),
    "ours.sc": ("ours: 3 libm sincos + _sc", MT + ": mass_coriolis_gravity_sc + fk_jacobian_sc"),
    "ours.mcg_fkj": ("ours: plain combined", MT + ": mass_coriolis_gravity + fk_jacobian, each its own trig"),
    "ours.plain": ("ours: four plain functions", MT + ": mass_matrix + coriolis_torque + gravity_torque + fk_jacobian"),
    "symforce.model_terms": ("SymForce 0.12 C++", MT + " (its Lagrangian, its CSE)"),
    "casadi.model_terms": ("CasADi CodeGenerator", MT + " (model_terms.casadi)"),
    "pinocchio.crba_nle_jacobian": (
        "Pinocchio (header-only)",
        "crba + nonLinearEffects (C dq + g) + computeFrameJacobian",
    ),
    "ours.forward_dynamics": ("ours: arm3_forward_dynamics", "ddq = M^-1 (tau - C dq - g)"),
    "symforce.forward_dynamics": ("SymForce 0.12 C++", "ddq by a symbolic LDL^T solve of its M"),
    "casadi.forward_dynamics": ("CasADi CodeGenerator", "ddq (forward_dynamics.casadi)"),
    "pinocchio.aba": ("Pinocchio (header-only)", "aba (ddq)"),
}


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if out.returncode != 0:
        raise RuntimeError(f"{shlex.join(cmd)}: exit {out.returncode}\n{out.stderr.strip()[-3000:]}")
    return out


def compile_once(cmd: list[str], inputs: list[Path], output: Path) -> Path:
    """Run cmd unless output is newer than every input and was made by the same command."""
    stamp = output.with_suffix(output.suffix + ".cmd")
    key = hashlib.sha256(shlex.join(cmd).encode()).hexdigest()
    if (
        output.exists()
        and stamp.exists()
        and stamp.read_text() == key
        and all(output.stat().st_mtime >= p.stat().st_mtime for p in inputs)
    ):
        return output
    output.parent.mkdir(parents=True, exist_ok=True)
    run(cmd)
    stamp.write_text(key)
    return output


# --- building ------------------------------------------------------------------------------------------------


def vector_trig_missing(library: str) -> str | None:
    """None if the VECTOR_TRIG=<library> build can run here, else why not: the generated file's own
    #error line (what -march=native lacks, an unknown library), a missing header, or no libmvec.so."""
    probe = subprocess.run(
        [CC, "-std=c99", *OPT, f"-DARM3_VECTOR_TRIG={library}", f"-I{GEN / 'c'}", "-E", "-o", os.devnull]
        + [str(GEN / "c" / "arm3.c")],
        capture_output=True,
        text=True,
    )
    if probe.returncode:
        errors = [
            line.split("error:", 1)[1].strip().removeprefix("#error").strip(' "')
            for line in probe.stderr.splitlines()
            if "error:" in line
        ]
        return errors[0] if errors else f"{CC} -E failed: {probe.stderr.strip()[:200]}"
    if library == "mvec":
        found = Path(run([CC, "-print-file-name=libmvec.so"]).stdout.strip())
        if not (found.is_absolute() and found.exists()):
            return f"{CC} finds no libmvec.so (glibc on x86-64)"
    return None


def vector_libraries(skipped: dict, prefix: str = "") -> list[str]:
    """The vector trig libraries whose builds can run here; skipped[...] = why not, for the others."""
    ok = []
    for lib in VECTOR_LIBRARIES:
        why = vector_trig_missing(lib)
        if why:
            skipped[f"{prefix}ours.*.{lib}_*"] = f"VECTOR_TRIG={lib}: {why}"
        else:
            ok.append(lib)
    return ok


def vector_link_flags(libraries: list[str]) -> list[str]:
    return [flag for lib in libraries for flag in VECTOR_LIBRARIES[lib]]


def build_ours(out: Path, name: str, flags: list[str], opt: list[str]) -> Path:
    """arm3.c + suite_ours.c of one build in one object, every global it defines prefixed with name_."""
    common = [CC, "-std=c99", *opt, *flags, f"-I{GEN / 'c'}", "-c"]
    a = compile_once(
        [*common, str(GEN / "c" / "arm3.c"), "-o", str(out / f"arm3_{name}.o")],
        [GEN / "c" / "arm3.c", GEN / "c" / "arm3.h"],
        out / f"arm3_{name}.o",
    )
    w = compile_once(
        [*common, str(SUITE / "suite_ours.c"), "-o", str(out / f"wrap_{name}.o")],
        [SUITE / "suite_ours.c", GEN / "c" / "arm3.h"],
        out / f"wrap_{name}.o",
    )
    joined, final = out / f"ours_{name}.joined.o", out / f"ours_{name}.o"
    run(["ld", "-r", str(a), str(w), "-o", str(joined)])
    names = [line.split()[-1] for line in run(["nm", "-g", "--defined-only", str(joined)]).stdout.splitlines()]
    syms = out / f"ours_{name}.syms"
    syms.write_text("".join(f"{s} {name}_{s}\n" for s in names))
    run(["objcopy", f"--redefine-syms={syms}", str(joined), str(final)])
    return final


def casadi_codegen(out: Path) -> Path:
    """casadi_arm3.c / .h: CodeGenerator of our saved model_terms and forward_dynamics, params and folded."""
    import casadi

    manifest = json.loads((GEN / "api" / "arm3.json").read_text(encoding="utf-8"))
    values = casadi.DM([v for group in manifest["params"] for v in group["values"]])
    cg = casadi.CodeGenerator("casadi_arm3.c", {"with_header": True, "casadi_real": "double"})
    for short, name, n_in in (("mt", "model_terms", 2), ("fd", "forward_dynamics", 3)):
        f = casadi.Function.load(str(GEN / "casadi" / "arm3" / f"{name}.casadi"))
        args = [casadi.SX.sym(f.name_in(i), f.sparsity_in(i)) for i in range(n_in)]
        p = casadi.SX.sym("params", f.sparsity_in(n_in))
        for suffix, inputs, outputs in (("params", [*args, p], f(*args, p)), ("folded", args, f(*args, values))):
            outputs = list(outputs) if isinstance(outputs, (list, tuple)) else [outputs]
            cg.add(casadi.Function(f"casadi_{short}_{suffix}", inputs, outputs))
    out.mkdir(parents=True, exist_ok=True)
    text_before = {p.name: p.read_bytes() for p in out.glob("casadi_arm3.*")}
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        for p in Path(tmp).iterdir():
            if text_before.get(p.name) != p.read_bytes():  # unchanged bytes keep their mtime: no recompile
                (out / p.name).write_bytes(p.read_bytes())
    return out / "casadi_arm3.c"


def symforce_codegen(out: Path, python: str) -> None:
    manifest = GEN / "api" / "arm3.json"
    script = ROOT / "benchmarks" / "codegen" / "symforce_model_terms.py"
    for build in ("params", "folded"):
        d = out / f"sf_{build}"
        cc = d / "symforce_model_terms.cc"
        if cc.exists() and cc.stat().st_mtime >= max(script.stat().st_mtime, manifest.stat().st_mtime):
            continue
        extra = ["--fold"] if build == "folded" else []
        run([python, str(script), str(manifest), str(d), "--suffix", f"_{build}", "--forward-dynamics", *extra])


def build_suite(out: Path, opt: list[str], vector: list[str], symforce: bool, casadi: bool, skipped: dict) -> Path:
    """The suite program of suite_main.c with every contender that builds (vector: the vector trig
    libraries to link); skipped[prefix] = why not."""
    objs, defs = [], []
    inc = [f"-I{GEN / 'c'}", f"-I{ROOT / 'benchmarks' / 'codegen'}"]
    for name, flags in BUILDS.items():
        if vector_library(name) not in (None, *vector):
            continue
        objs.append(build_ours(out, name, flags, opt))
    defs += [f"-DBENCH_{lib.upper()}" for lib in vector]
    objs.append(
        compile_once(
            [CC, "-std=c99", *opt, f"-I{GEN / 'c'}", "-c", str(GEN / "c" / "arm3.c"), "-o", str(out / "arm3_ref.o")],
            [GEN / "c" / "arm3.c", GEN / "c" / "arm3.h"],
            out / "arm3_ref.o",
        )
    )
    cxx = [CXX, "-std=c++17", *opt, "-DNDEBUG", "-I/usr/include/eigen3", f"-I{GEN / 'c'}"]
    if symforce:
        try:
            for build in ("params", "folded"):
                d = BUILD / f"sf_{build}"
                src = d / "symforce_model_terms.cc"
                objs.append(
                    compile_once(
                        [*cxx, f"-I{d}", "-c", str(src), "-o", str(out / f"sf_{build}.o")],
                        [src, *d.glob("sym/*.h")],
                        out / f"sf_{build}.o",
                    )
                )
            defs.append("-DBENCH_SYMFORCE")
        except RuntimeError as err:
            skipped["symforce"] = f"build failed: {err}"
            objs = [o for o in objs if not o.name.startswith("sf_")]
    try:
        cdir = BUILD / "casadi"
        if not casadi:
            raise FileNotFoundError("no CasADi code generated")
        c_objs = [
            compile_once(
                [
                    CC,
                    "-std=c99",
                    *opt,
                    f"-I{cdir}",
                    "-c",
                    str(cdir / "casadi_arm3.c"),
                    "-o",
                    str(out / "casadi_arm3.o"),
                ],
                [cdir / "casadi_arm3.c"],
                out / "casadi_arm3.o",
            ),
            compile_once(
                [
                    CC,
                    "-std=c99",
                    *opt,
                    f"-I{cdir}",
                    f"-I{GEN / 'c'}",
                    "-c",
                    str(SUITE / "suite_casadi.c"),
                    "-o",
                    str(out / "suite_casadi.o"),
                ],
                [SUITE / "suite_casadi.c", cdir / "casadi_arm3.h", GEN / "c" / "arm3.h"],
                out / "suite_casadi.o",
            ),
        ]
        objs += c_objs
        defs.append("-DBENCH_CASADI")
    except (RuntimeError, FileNotFoundError) as err:
        skipped.setdefault("casadi", f"build failed: {err}")
    pin = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "include"
    try:
        src = SUITE / "suite_pinocchio.cpp"
        objs.append(
            compile_once(
                [*cxx, *PIN_DEFS, f"-I{pin}", "-c", str(src), "-o", str(out / "suite_pinocchio.o")],
                [src, GEN / "c" / "arm3.h"],
                out / "suite_pinocchio.o",
            )
        )
        defs.append("-DBENCH_PINOCCHIO")
    except RuntimeError as err:
        skipped["pinocchio"] = f"build failed: {err}"
    main = compile_once(
        [CC, "-std=c99", *opt, *defs, *inc, "-c", str(SUITE / "suite_main.c"), "-o", str(out / "suite_main.o")],
        [SUITE / "suite_main.c", ROOT / "benchmarks" / "codegen" / "bench_harness.h", GEN / "c" / "arm3.h"],
        out / "suite_main.o",
    )
    exe = out / "suite"
    run([CXX, str(main), *map(str, objs), *vector_link_flags(vector), "-lm", "-o", str(exe)])
    return exe


# --- running -------------------------------------------------------------------------------------------------


def callgrind_count(exe: Path, ident: str, states: int, loop: str = "suite_count_loop") -> float:
    """Instructions per call of contender ident (callgrind, inside the program's counting loop only)."""
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "cg.out"
        run(
            [
                "valgrind",
                "--tool=callgrind",
                f"--callgrind-out-file={f}",
                "--collect-atstart=no",
                f"--toggle-collect={loop}",
                str(exe),
                "count",
                ident,
                str(states),
            ]
        )
        for line in f.read_text().splitlines():
            if line.startswith(("totals:", "summary:")):
                return int(line.split()[1]) / states
    raise RuntimeError(f"callgrind wrote no totals for {ident}")


def sim_rows(steps: int, rounds: int) -> list[dict]:
    """Our closed-loop RK4 step and mujoco.rollout RK4 / Euler, per step, rotated rounds."""
    sys.path.insert(0, str(ROOT / "benchmarks" / "sim"))
    import bench_step as bs  # noqa: E402  (sets up sys.path for sim/ and tests/)
    import mujoco
    import numpy as np
    from mujoco import rollout

    sc = bs._scenario("task10_observer_no_wall", steps)
    gains = bs.resolve(sc, bs.generated_model(sc.robot))
    cfg = bs.loop_config(sc, gains, bs.measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt))
    record = bs.native.allocate_record(sc.dof, sc.n_steps)
    for arr in record.values():
        arr.fill(0.0)

    class _TimedLib:  # the loaded library, with the thread CPU and wall time of its sim_run call recorded
        def __init__(self, lib):
            self._lib, self.cpu_ns, self.wall_ns = lib, 0, 0

        def __getattr__(self, name):
            return getattr(self._lib, name)

        def sim_run(self, *a):
            c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
            status = self._lib.sim_run(*a)
            self.cpu_ns, self.wall_ns = time.thread_time_ns() - c0, time.perf_counter_ns() - w0
            return status

    class _Loop:  # sim.native.run's view of the library: only the loop (sim_run) is timed, as bench_step.py does
        def __init__(self, real):
            self.ffi, self.dof, self.api, self.lib = real.ffi, real.dof, real.api, _TimedLib(real.lib)

    loop = _Loop(bs.native.load(sc.robot.name))

    def ours():
        bs.native.run(loop, cfg, sc.q0, sc.dq0, sc.n_steps, None, record)
        return loop.lib.cpu_ns, loop.lib.wall_ns

    def mj(integrator):
        model, data, state0 = bs._mujoco(steps)
        model.opt.integrator = integrator
        states = np.zeros((1, steps, state0.size))
        sensors = np.zeros((1, steps, max(model.nsensordata, 1)))[:, :, : model.nsensordata]

        def step_all():
            rollout.rollout(model, data, state0[None, :], nstep=steps, state=states, sensordata=sensors)

        return model, step_all

    rk4_model, rk4 = mj(mujoco.mjtIntegrator.mjINT_RK4)
    _, euler = mj(mujoco.mjtIntegrator.mjINT_EULER)
    # The check: MuJoCo's acceleration of this MJCF (passive: its joint damping) equals our forward dynamics
    # with the same damping torque, at seeded states; else its rows are not timed.
    from sim.model import generated_model

    gm = generated_model(sc.robot)
    data = mujoco.MjData(rk4_model)
    rng = np.random.default_rng(20240613)
    worst = 0.0
    for _ in range(64):
        q, dq = rng.uniform(-np.pi, np.pi, sc.dof), rng.uniform(-2, 2, sc.dof)
        data.qpos[:], data.qvel[:], data.qfrc_applied[:] = q, dq, 0.0
        mujoco.mj_forward(rk4_model, data)
        ours_ddq = gm.forward_dynamics(q, dq, -np.asarray(sc.joint_damping) * dq)
        worst = max(worst, float(np.max(np.abs(data.qacc - ours_ddq)) / max(1.0, float(np.max(np.abs(ours_ddq))))))
    mj_ok = worst <= 1e-9
    entries = [
        ("sim.ours.rk4", "ours: C closed loop", "Task 10 impedance + observer + plant, 4 forward dynamics", ours, True),
        ("sim.mujoco.rk4", "MuJoCo rollout", "passive arm (joint damping only), one mj_step", rk4, mj_ok),
        ("sim.mujoco.euler", "MuJoCo rollout", "passive arm (joint damping only), one mj_step", euler, mj_ok),
    ]
    builds = {"sim.ours.rk4": "RK4, folded, sim/build.py", "sim.mujoco.rk4": "RK4", "sim.mujoco.euler": "Euler"}
    for _, _, _, f, ok in entries:
        if ok:
            f()  # warm-up
    cpu: dict[str, list[float]] = {e[0]: [] for e in entries}
    wall: dict[str, list[float]] = {e[0]: [] for e in entries}
    live = [e for e in entries if e[4]]
    for r in range(rounds):
        for k in range(len(live)):
            ident, _, _, f, _ = live[(k + r) % len(live)]
            c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
            inner = f()
            c1, w1 = time.thread_time_ns(), time.perf_counter_ns()
            c, w = inner if inner is not None else (c1 - c0, w1 - w0)
            cpu[ident].append(c / steps)
            wall[ident].append(w / steps)
    rows = []
    for ident, contender, computes, _, ok in entries:
        row = {
            "id": ident,
            "group": "sim_step",
            "contender": contender,
            "computes": computes,
            "build": builds[ident],
            "check": {"MuJoCo qacc vs our forward dynamics": worst} if "mujoco" in ident else {},
        }
        if ok:
            row.update(status="ok", cpu_ns=_spread(cpu[ident]), wall_ns={"median": statistics.median(wall[ident])})
        else:
            row["status"] = f"MuJoCo's acceleration differs from ours by {worst:.3g}: not timed"
        rows.append(row)
    return rows


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def derivation_rows(repeats: int) -> tuple[list[dict], str]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "derive.json"
        proc = subprocess.run(
            [
                sys.executable,
                str(ROOT / "benchmarks" / "derive_benchmark.py"),
                "--lagrange",
                "--repeats",
                str(repeats),
                "--json",
                str(out),
            ],
            capture_output=True,
            text=True,
        )
        if proc.returncode:
            return [{"id": "derive", "group": "derivation", "status": f"FAIL: {proc.stdout}{proc.stderr}"[-2000:]}], ""
        data = json.loads(out.read_text())
    rows = []
    for n, runs in data["runs_s"].items():
        for key, ident, contender, computes in (
            (
                "kinematics + dynamics",
                "ours.to_m",
                "ours: derive, kin. + dynamics",
                "kinematics + dynamics: M, C, g, forward dynamics, simplified",
            ),
            ("total", "ours.all", "ours: derive, every stage", "every expression of python -m derive"),
            ("LagrangesMethod", "sympy.lagranges_method", "sympy LagrangesMethod", "LagrangesMethod: M, forcing"),
        ):
            check = {}
            if key == "LagrangesMethod":
                check = {"M, forcing vs ours": data["runs_s"][n]["LagrangesMethod check"][0]}
            rows.append(
                {
                    "id": f"derive.{ident}.n{n}",
                    "group": "derivation",
                    "contender": contender,
                    "computes": computes,
                    "build": f"{n} links",
                    "status": "ok",
                    "check": check,
                    "wall_ms": {k: v * 1e3 for k, v in _spread(runs[key]).items()},
                }
            )
    return rows, proc.stdout


def machine(opt: list[str]) -> dict:
    model = next(
        (
            ln.split(":", 1)[1].strip()
            for ln in Path("/proc/cpuinfo").read_text().splitlines()
            if ln.startswith("model name")
        ),
        platform.processor(),
    )

    def version(cmd):
        try:
            return run(cmd).stdout.splitlines()[0]
        except (RuntimeError, FileNotFoundError, IndexError):
            return None

    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as pkg_version

    packages = {}
    for name in ("casadi", "pin", "mujoco", "sympy", "numpy"):
        try:
            packages[name] = pkg_version(name)
        except PackageNotFoundError:
            packages[name] = None
    flags = set(" ".join(ln for ln in Path("/proc/cpuinfo").read_text().splitlines() if ln.startswith("flags")).split())
    try:
        target = run([CC, *opt, "-Q", "--help=target"]).stdout
        march = next((ln.split()[-1] for ln in target.splitlines() if ln.strip().startswith("-march=")), None)
    except RuntimeError:
        march = None
    return {
        "hostname": platform.node(),
        "cpu_flags": sorted(flags & {"sse4_2", "avx", "avx2", "fma", "avx512f"}),
        "march_native_is": march,
        "cxx_flags": " ".join(["-std=c++17", *opt, "-DNDEBUG"]),
        "cpu_model": model,
        "cpus": os.cpu_count(),
        "load_average_at_start": os.getloadavg(),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "cc": version([CC, "--version"]),
        "cxx": version([CXX, "--version"]),
        "flags": " ".join(opt),
        "valgrind": version(["valgrind", "--version"]),
        "packages": packages,
    }


# --- the table -----------------------------------------------------------------------------------------------


def _is_ours(row: dict) -> bool:
    """Our entries: ids ours.*, sim.ours.*; of the derivation, ours kinematics + dynamics (the stages to M)."""
    if row["group"] == "derivation":
        return ".ours.to_m." in row["id"]
    return row["id"].startswith(("ours.", "sim.ours."))


def _ratio_key(row: dict) -> tuple:
    """The rows one ratio_to_our_best compares: a group; of the derivation, a group and link count; of the
    spatial Python rows, a group and function."""
    if row["group"] == "derivation":
        return row["group"], row.get("build")
    return row["group"], row.get("function") if row["group"].startswith("spatial.") else None


def ratios(rows: list[dict]) -> None:
    """ratio_to_our_best: each row's median over the smallest median among our entries of its group
    (of the derivation: of its group and link count; of the spatial Python rows: of its function)."""
    for key in {_ratio_key(r) for r in rows}:
        sel = [r for r in rows if _ratio_key(r) == key]
        unit = "wall_ms" if key[0] == "derivation" else "cpu_ns"
        ours = [r[unit]["median"] for r in sel if r["status"] == "ok" and _is_ours(r)]
        for r in sel:
            if r["status"] == "ok" and ours:
                r["ratio_to_our_best"] = r[unit]["median"] / min(ours)


def table(rows: list[dict]) -> str:
    titles = {
        "model_terms": "M + C dq + g + J per state (ns, thread CPU median [min, max]; wall median)",
        "forward_dynamics": "forward dynamics per state (ns)",
        "sim_step": "simulation, per 1 ms step (ns)",
        "derivation": "derivation, per run in a fresh interpreter (ms of wall time, interpreter start excluded)",
    }
    lines = []
    for group, title in titles.items():
        sel = [r for r in rows if r["group"] == group]
        if not sel:
            continue
        lines += [
            "",
            title,
            f"  {'contender':<30s} {'build':<26s} {'median':>9s} {'[min, max]':>20s} "
            f"{'wall':>9s} {'x best':>7s} {'Ir/call':>8s}",
        ]
        for r in sel:
            head = f"  {r.get('contender', r['id']):<30.30s} {r.get('build', ''):<26.26s}"
            if r["status"] != "ok":
                lines.append(f"{head} {r['status'][:90]}")
                continue
            t = r.get("cpu_ns") or r["wall_ms"]
            wall = r["wall_ns"]["median"] if "wall_ns" in r else t["median"]
            ir = f"{r['instructions_per_call']:8.0f}" if r.get("instructions_per_call") else f"{'-':>8s}"
            rng = f"[{t['min']:.1f}, {t['max']:.1f}]"
            lines.append(f"{head} {t['median']:9.1f} {rng:>20s} {wall:9.1f} {r.get('ratio_to_our_best', 0):7.2f} {ir}")
    spatial = [r for r in rows if r["group"].startswith("spatial.")]
    if spatial:
        import spatial_bench  # noqa: E402  (on sys.path once the spatial part ran)

        lines.append(spatial_bench.table(spatial))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--symforce-python", help="a Python with symforce==0.12.0 (make bench: build/bench/venv)")
    ap.add_argument("--states", type=int, default=16384)
    ap.add_argument("--rounds", type=int, default=41)
    ap.add_argument("--sim-steps", type=int, default=50_000)
    ap.add_argument("--sim-rounds", type=int, default=9)
    ap.add_argument("--derive-repeats", type=int, default=3)
    ap.add_argument("--count-states", type=int, default=1024, help="states per callgrind run")
    ap.add_argument("--spatial-states", type=int, default=16384)
    ap.add_argument("--spatial-rounds", type=int, default=41)
    ap.add_argument("--spatial-python-batch", type=int, default=4096)
    ap.add_argument("--spatial-python-rounds", type=int, default=9)
    ap.add_argument("--only", choices=("c", "sim", "derive", "spatial"), action="append", help="run only these parts")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "results.json")
    args = ap.parse_args(argv)
    parts = set(args.only or ("c", "sim", "derive", "spatial"))
    started = datetime.datetime.now(datetime.UTC)
    info = machine(OPT)
    skipped: dict[str, str] = {}
    rows: list[dict] = []
    failed = False

    if "c" in parts:
        vector = vector_libraries(skipped)
        symforce = bool(args.symforce_python)
        if symforce:
            try:
                symforce_codegen(BUILD, args.symforce_python)
                info["packages"]["symforce"] = run(
                    [args.symforce_python, "-c", "import symforce; print(symforce.__version__)"]
                ).stdout.strip()
            except RuntimeError as err:
                skipped["symforce"] = f"code generation failed: {err}"
                symforce = False
        else:
            skipped["symforce"] = "no --symforce-python (make bench installs it into build/bench/venv)"
        try:
            casadi_codegen(BUILD / "casadi")
        except Exception as err:  # noqa: BLE001  (any CasADi failure drops its rows, with the reason)
            skipped["casadi"] = f"CodeGenerator failed: {err}"
        log("bench: building the C contenders (-O3 -march=native)")
        casadi_ok = "casadi" not in skipped
        exe = build_suite(BUILD / "native", OPT, vector, symforce, casadi_ok, skipped)
        log(f"bench: timing {args.states} states x {args.rounds} rounds")
        proc = subprocess.run([str(exe), "time", str(args.states), str(args.rounds)], capture_output=True, text=True)
        if proc.returncode not in (0, 1):
            raise RuntimeError(f"{exe}: exit {proc.returncode}\n{proc.stderr}")
        if proc.stderr.strip():
            log(proc.stderr.strip())
        failed |= proc.returncode == 1
        timed = json.loads(proc.stdout)
        info["c_states"], info["c_rounds"] = timed["states"], timed["rounds"]
        for group, g in timed["groups"].items():
            for r in g["rows"]:
                prefix, build = r["id"].rsplit(".", 1)
                contender, computes = ROWS[prefix]
                rows.append(
                    {
                        **r,
                        "group": group,
                        "contender": contender,
                        "computes": computes,
                        "build": BUILD_LABEL.get(build, build),
                        "reference": g["reference"],
                        "tolerance": g["tolerance"],
                    }
                )
        # Instructions per call: valgrind 3.19 decodes no AVX-512, so where the CPU has it the counted
        # program is the same sources built with -mno-avx512f added (recorded in results.json).
        count_opt = OPT + (["-mno-avx512f"] if " avx512f" in Path("/proc/cpuinfo").read_text() else [])
        info["instructions_flags"] = " ".join(count_opt)
        try:
            vexe = (
                exe if count_opt == OPT else build_suite(BUILD / "counted", count_opt, vector, symforce, casadi_ok, {})
            )
            ok_rows = [r for r in rows if r["status"] == "ok"]
            log(f"bench: callgrind, {len(ok_rows)} contenders x {args.count_states} states")
            with ThreadPoolExecutor(max_workers=2) as pool:
                counts = pool.map(lambda r: callgrind_count(vexe, r["id"], args.count_states), ok_rows)
                for r, c in zip(ok_rows, counts):
                    r["instructions_per_call"] = c
        except (RuntimeError, FileNotFoundError) as err:
            skipped["instructions_per_call"] = f"valgrind: {err}"
    if "sim" in parts:
        log(f"bench: simulation, {args.sim_steps} steps x {args.sim_rounds} rounds")
        sim = sim_rows(args.sim_steps, args.sim_rounds)
        failed |= any(r["status"] != "ok" for r in sim)
        rows += sim
        info["sim_steps"], info["sim_rounds"] = args.sim_steps, args.sim_rounds
    if "spatial" in parts:
        sys.path.insert(0, str(ROOT / "benchmarks" / "spatial"))
        import spatial_bench  # noqa: E402

        try:
            sp_rows, sp_info, sp_skipped, sp_failed = spatial_bench.run(
                states=args.spatial_states,
                rounds=args.spatial_rounds,
                count_states=args.count_states,
                python_batch=args.spatial_python_batch,
                python_rounds=args.spatial_python_rounds,
            )
            rows += sp_rows
            info.update(sp_info)
            skipped.update(sp_skipped)
            failed |= sp_failed
        except spatial_bench.SpatialError as err:
            rows.append({"id": "spatial", "group": "spatial", "status": f"FAIL: {err}"})
            failed = True
    if "derive" in parts:
        log(f"bench: derivation, 3 4 5 links x {args.derive_repeats} fresh runs each, ours and LagrangesMethod")
        der, _ = derivation_rows(args.derive_repeats)
        failed |= any(r["status"] != "ok" for r in der)
        rows += der
    ratios(rows)
    info["date"] = started.isoformat(timespec="seconds")
    info["load_average_at_end"] = os.getloadavg()
    info["duration_s"] = round((datetime.datetime.now(datetime.UTC) - started).total_seconds(), 1)
    text = table(rows)
    print(f"make bench: {info['cpu_model']}, {info['cpus']} CPUs, {info['cc']}, {info['flags']}, {info['date']}")
    print(text)
    for what, why in skipped.items():
        print(f"skipped {what}: {why.splitlines()[0]}")
    for r in rows:
        if r["status"] != "ok":
            print(f"FAIL {r['id']}: {r['status'].splitlines()[0]}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(ROOT))
    from armgen.output import atomic_file  # noqa: E402  (a failed write leaves the previous results as they were)

    with atomic_file(args.out) as tmp:
        tmp.write_text(
            json.dumps({"machine": info, "skipped": skipped, "rows": rows}, indent=1) + "\n", encoding="utf-8"
        )
    print(f"wrote {args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
