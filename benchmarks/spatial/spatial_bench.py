"""make bench's spatial rows (issue 14): our generated C for the Panda and the UR5 against Pinocchio C++.

    .venv/bin/python benchmarks/spatial/spatial_bench.py [--states 16384] [--rounds 41] [--out FILE]
    (make bench runs it as benchmarks/bench.py's "spatial" part: --only spatial)

For each robot: its URDF from example-robot-data (the pin wheel's cmeel prefix) through the real CLI,
``python -m derive --robot URDF --tip ... [--lock ...] --name ROBOT --out build/bench/spatial/gen/ROBOT``
(rerun only when derive/, armgen/ or the URDF changed; a failure stops the spatial part with the CLI's
message); Pinocchio's model of the same URDF built in Python (pinocchio.buildModelFromUrdf, the locked
joints removed by buildReducedModel) and written out as data (build/bench/spatial/ROBOT/pin_model.h) from
which spatial_pinocchio.cpp builds the pinocchio::Model by hand in C++ (Pinocchio's prebuilt URDF parser
is never called from the -march=native program); that hand-built model is checked against the Python one
(every function, 16 states, to 1e-12) before anything is timed. Then spatial_main.c (the method of
benchmarks/suite: one signature, separate translation units, 16,384 rotating seeded states, every
contender checked against Pinocchio to 1e-9 before timing, interleaved rounds in rotated order, thread
CPU median [min, max] and wall median), callgrind instructions per call, and the Python rows: the
generated numpy module (python/ROBOT.py) and the cffi bindings (python/ROBOT_c.py, when
``python -m derive.bindings`` builds them) batched over the states, against a loop over Pinocchio's
Python bindings.

Rows: group ``spatial.ROBOT.FUNCTION`` (C) or ``spatial.ROBOT.python``; ``pinocchio_over_ours`` is
Pinocchio's median over the row's; ``ops`` is the op count the generated header states for the function
(the _sc twin's for the VECTOR_TRIG=sleef and =mvec builds, which run the _sc body after the vector trig).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import json
import re
import statistics
import subprocess
import sys
import sysconfig
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = ROOT / "benchmarks" / "spatial"
BUILD = ROOT / "build" / "bench" / "spatial"
sys.path.insert(0, str(ROOT / "benchmarks"))
import bench as suite  # noqa: E402  (run, compile_once, the vector trig libraries, the compilers and flags)

PIN_DEFS = [*suite.PIN_DEFS, "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]  # rnea's 7-argument visitor needs > 6
CHECK_TOL = 1e-9
MODEL_TOL = 1e-12


@dataclass(frozen=True)
class Robot:
    urdf: str  # under example-robot-data's robots/
    tip: str
    lock: tuple[str, ...] = ()


ROBOTS = {
    "panda": Robot("panda_description/urdf/panda.urdf", "panda_hand", ("panda_finger_joint1", "panda_finger_joint2")),
    "ur5": Robot("ur_description/urdf/ur5_robot.urdf", "tool0"),
}

# group: (our function, Pinocchio's, what both compute, the issue's target for Pinocchio / ours)
FUNCTIONS = {
    "rnea": ("inverse_dynamics", "rnea", "tau from q, dq, ddq (RNEA)", 6.0),
    "crba": ("mass_matrix", "crba", "M(q) (upper triangle compared)", 4.0),
    "aba": ("forward_dynamics", "aba", "ddq from q, dq, tau", 4.0),
    "jacobian": ("jacobian", "computeFrameJacobian", "6 x n J of the tool frame, LOCAL_WORLD_ALIGNED", 4.0),
    "coriolis": ("coriolis_matrix", "computeCoriolisMatrix", "C(q, dq)", 6.0),
    "gravity": ("gravity_torque", "computeGeneralizedGravity", "g(q)", None),
}
VECTOR_TRIG_TARGET = {"rnea": 10.0}
BUILDS = {  # build -> (flags with {P} the robot's upper-case prefix, label): bench.py's builds of arm3
    build: ([f.replace("ARM3", "{P}") for f in flags], suite.BUILD_LABEL[build])
    for build, flags in suite.BUILDS.items()
}
PYTHON_TARGET = 50.0


class SpatialError(RuntimeError):
    """The spatial part cannot run (generation, build or model check failed); the message says why."""


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def robots_dir() -> Path:
    return Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


# --- generation ----------------------------------------------------------------------------------------------


def _tree_digest(h, folder: Path) -> None:
    for p in sorted(folder.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            h.update(str(p.relative_to(ROOT)).encode())
            h.update(p.read_bytes())


def generate(name: str, robot: Robot, gen_root: Path) -> Path:
    """gen_root/name from python -m derive (the real CLI), unless the same command over the same derive/,
    armgen/ and URDF made it already."""
    urdf = robots_dir() / robot.urdf
    if not urdf.exists():
        raise SpatialError(f"{urdf}: not found (example-robot-data comes with the pin wheel)")
    out = gen_root / name
    cmd = [sys.executable, "-m", "derive", "--robot", str(urdf), "--tip", robot.tip]
    if robot.lock:
        cmd += ["--lock", ",".join(robot.lock)]
    cmd += ["--name", name, "--out", str(out)]
    h = hashlib.sha256(" ".join(cmd).encode())
    for folder in (ROOT / "derive", ROOT / "armgen"):
        _tree_digest(h, folder)
    h.update(urdf.read_bytes())
    stamp = gen_root / f"{name}.stamp"
    if stamp.exists() and stamp.read_text() == h.hexdigest() and (out / "c" / f"{name}.c").exists():
        return out
    log(f"bench: spatial: python -m derive --robot {robot.urdf} --name {name} (about a minute)")
    gen_root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if proc.returncode:
        tail = (proc.stdout + proc.stderr).strip().splitlines()[-12:]
        raise SpatialError(f"python -m derive for {name} failed (exit {proc.returncode}):\n  " + "\n  ".join(tail))
    log(f"bench: spatial: {name} generated in {time.perf_counter() - t0:.0f} s")
    stamp.write_text(h.hexdigest())
    return out


def header_info(header: Path, name: str) -> tuple[int, dict[str, dict]]:
    """(dof, {function: {"params": ops, "folded": ops, "params_printed": .., "folded_printed": ..}}) from the
    generated header's comments ("ops: A with parameters from p, B with X_FOLD_PARAMS (...); C / D ...")."""
    text = header.read_text(encoding="utf-8")
    m = re.search(rf"#define {name.upper()}_DOF (\d+)", text)
    if not m:
        raise SpatialError(f"{header}: no {name.upper()}_DOF")
    ops: dict[str, dict] = {}
    for block in re.findall(r"/\*\n(.*?)\*/", text, flags=re.S):
        head = re.match(rf" \* {name}_(\w+): ", block)
        count = re.search(
            r"ops: (\d+) with parameters from p, (\d+) with \w+_FOLD_PARAMS[^;]*; (\d+) / (\d+) counting", block
        )
        if head and count:
            a, b, c, d = map(int, count.groups())
            ops[head.group(1)] = {"params": a, "folded": b, "params_printed": c, "folded_printed": d}
    return int(m.group(1)), ops


# --- Pinocchio's model ---------------------------------------------------------------------------------------


def python_model(robot: Robot):
    """Pinocchio's model of the URDF (its Python parser), the locked joints removed; (model, tool frame id)."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(robots_dir() / robot.urdf))
    if robot.lock:
        ids = [full.getJointId(j) for j in robot.lock]
        if any(i >= full.njoints for i in ids):
            raise SpatialError(f"{robot.urdf}: no joint among {robot.lock}")
        model = pin.buildReducedModel(full, ids, pin.neutral(full))
    else:
        model = full
    if not model.existFrame(robot.tip):
        raise SpatialError(f"{robot.urdf}: no frame {robot.tip}")
    return model, model.getFrameId(robot.tip)


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def pin_model_header(name: str, robot: Robot) -> str:
    """The C table (spatial_pin.h's sp_pin_model) of Pinocchio's Python model of the robot."""
    model, fid = python_model(robot)
    if model.nq != model.nv:
        raise SpatialError(f"{name}: Pinocchio's model has nq {model.nq} != nv {model.nv}")
    joints = []
    for i in range(1, model.njoints):
        jm, short = model.joints[i], model.joints[i].shortname()
        m = re.fullmatch(r"JointModel(R|P|RUB)([XYZ])", short)
        if m:
            kind, axis = ("P" if m.group(1) == "P" else "R"), _AXES[m.group(2)]
        elif short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
            kind, axis = ("R" if "Revolute" in short else "P"), tuple(float(a) for a in jm.axis)
        else:
            raise SpatialError(f"{name}: joint {model.names[i]} is a {short}: not a revolute or prismatic joint")
        pl, inertia = model.jointPlacements[i], model.inertias[i]
        it = inertia.inertia
        joints.append(
            (
                model.names[i],
                kind,
                axis,
                pl.rotation.flatten(),
                pl.translation,
                inertia.mass,
                inertia.lever,
                [it[0, 0], it[0, 1], it[0, 2], it[1, 1], it[1, 2], it[2, 2]],
            )
        )
    frame = model.frames[fid]
    if frame.parentJoint != model.njoints - 1:
        raise SpatialError(f"{name}: frame {robot.tip} is not on the last joint")

    def arr(xs) -> str:
        return "{" + ", ".join(repr(float(x)) for x in xs) + "}"

    lines = [
        f"/* Written by benchmarks/spatial/spatial_bench.py from pinocchio.buildModelFromUrdf({robot.urdf})"
        + (f", buildReducedModel locking {', '.join(robot.lock)}" if robot.lock else "")
        + ". */",
        f"static const sp_pin_joint SP_PIN_JOINTS[{len(joints)}] = {{",
    ]
    for jn, kind, axis, rot, tr, mass, lever, inertia6 in joints:
        lines.append(
            f"    {{\"{jn}\", '{kind}', {arr(axis)}, {arr(rot)}, {arr(tr)}, {float(mass)!r}, {arr(lever)}, "
            f"{arr(inertia6)}}},"
        )
    lines += [
        "};",
        f'static const sp_pin_model SP_PIN_MODEL_DATA = {{{len(joints)}, SP_PIN_JOINTS, "{robot.tip}", '
        f"{arr(frame.placement.rotation.flatten())}, {arr(frame.placement.translation)}, "
        f"{arr(model.gravity.linear)}}};",
        "",
    ]
    return "\n".join(lines)


def python_reference(model, fid, group: str, q, dq, x, data=None):
    """Pinocchio's Python result of one group at one state, copied and flattened as spatial_main.c's outputs."""
    import numpy as np
    import pinocchio as pin

    data = data if data is not None else model.createData()
    if group == "rnea":
        return np.array(pin.rnea(model, data, q, dq, x))
    if group == "crba":
        return np.array(pin.crba(model, data, q)).flatten()
    if group == "aba":
        return np.array(pin.aba(model, data, q, dq, x))
    if group == "jacobian":
        return np.array(pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)).flatten()
    if group == "coriolis":
        return np.array(pin.computeCoriolisMatrix(model, data, q, dq)).flatten()
    return np.array(pin.computeGeneralizedGravity(model, data, q))


def check_hand_built_model(exe: Path, name: str, robot: Robot, states: int = 16) -> float:
    """The C++ hand-built model against Pinocchio's Python model of the URDF: every function at the first
    states, to MODEL_TOL of each output's largest entry; the largest difference (SpatialError beyond)."""
    import numpy as np

    model, fid = python_model(robot)
    n = model.nv
    worst = 0.0
    for group in FUNCTIONS:
        out = suite.run([str(exe), "dump", f"pinocchio.{group}", str(states)]).stdout
        for line in out.splitlines():
            d = json.loads(line)
            got = np.array(d["out"])
            ref = python_reference(model, fid, group, np.array(d["q"]), np.array(d["dq"]), np.array(d["x"]))
            if group == "crba":
                mask = np.triu(np.ones((n, n), bool)).flatten()
                got, ref = got[mask], ref[mask]
            err = float(np.max(np.abs(got - ref)) / max(1e-300, float(np.max(np.abs(ref)))))
            worst = max(worst, err)
            if not err <= MODEL_TOL:
                raise SpatialError(
                    f"{name}: Pinocchio C++ on the hand-built model differs from pinocchio.buildModelFromUrdf "
                    f"(Python) in {group} by {err:.3g}: the model table is wrong"
                )
    return worst


# --- building ------------------------------------------------------------------------------------------------


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text() != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def build_pinocchio(out: Path, opt: list[str]) -> Path:
    """spatial_pinocchio.o: every algorithm instantiated here (robot-independent; a few minutes the first
    time, then cached)."""
    pin = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "include"
    src = HERE / "spatial_pinocchio.cpp"
    cmd = [suite.CXX, "-std=c++17", *opt, "-DNDEBUG", *PIN_DEFS, "-I/usr/include/eigen3", f"-I{pin}", f"-I{HERE}"]
    return suite.compile_once(
        [*cmd, "-c", str(src), "-o", str(out / "spatial_pinocchio.o")],
        [src, HERE / "spatial_pin.h"],
        out / "spatial_pinocchio.o",
    )


def build_ours(out: Path, name: str, gen: Path, build: str, opt: list[str]) -> Path:
    """<robot>.c + spatial_ours.c of one build in one object, every global it defines prefixed with build_."""
    c = gen / "c"
    flags = [f.format(P=name.upper()) for f in BUILDS[build][0]]
    common = [suite.CC, "-std=c99", *opt, *flags, f"-I{c}", f'-DSP_HEADER="{name}.h"', f"-DSP_PREFIX={name}", "-c"]
    src, hdr = c / f"{name}.c", c / f"{name}.h"
    a = suite.compile_once(
        [*common, str(src), "-o", str(out / f"{name}_{build}.o")], [src, hdr], out / f"{name}_{build}.o"
    )
    w = suite.compile_once(
        [*common, str(HERE / "spatial_ours.c"), "-o", str(out / f"wrap_{build}.o")],
        [HERE / "spatial_ours.c", hdr],
        out / f"wrap_{build}.o",
    )
    joined, final = out / f"ours_{build}.joined.o", out / f"ours_{build}.o"
    suite.run(["ld", "-r", str(a), str(w), "-o", str(joined)])
    names = [ln.split()[-1] for ln in suite.run(["nm", "-g", "--defined-only", str(joined)]).stdout.splitlines()]
    syms = out / f"ours_{build}.syms"
    syms.write_text("".join(f"{s} {build}_{s}\n" for s in names))
    suite.run(["objcopy", f"--redefine-syms={syms}", str(joined), str(final)])
    return final


def build_program(out: Path, name: str, gen: Path, dof: int, vector: list[str], pin_obj: Path, opt: list[str]) -> Path:
    builds = [b for b in BUILDS if suite.vector_library(b) in (None, *vector)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        objs = list(pool.map(lambda b: build_ours(out, name, gen, b, opt), builds))
    c = gen / "c"
    defs = [f'-DSP_HEADER="{name}.h"', f"-DSP_PREFIX={name}", f"-DSP_N={dof}", '-DSP_PIN_MODEL="pin_model.h"']
    defs += [f"-DSP_{lib.upper()}" for lib in vector]
    src = HERE / "spatial_main.c"
    main = suite.compile_once(
        [
            suite.CC,
            "-std=c99",
            *opt,
            *defs,
            f"-I{c}",
            f"-I{HERE}",
            f"-I{out.parent}",
            "-c",
            str(src),
            "-o",
            str(out / "spatial_main.o"),
        ],
        [src, HERE / "spatial_pin.h", out.parent / "pin_model.h", c / f"{name}.h"],
        out / "spatial_main.o",
    )
    exe = out / "spatial"
    suite.run(
        [suite.CXX, str(main), *map(str, objs), str(pin_obj), *suite.vector_link_flags(vector), "-lm", "-o", str(exe)]
    )
    return exe


# --- running -------------------------------------------------------------------------------------------------


def callgrind_count(exe: Path, ident: str, states: int) -> float:
    """Instructions per call of contender ident (suite.callgrind_count, inside sp_count_loop only)."""
    return suite.callgrind_count(exe, ident, states, loop="sp_count_loop")


def exe_id(row: dict) -> str:
    """spatial_main.c's id of a C row: pinocchio.GROUP or ours.GROUP.BUILD."""
    parts = row["id"].split(".")
    return ".".join([parts[0], *parts[2:]])


def _spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def c_rows(name: str, exe: Path, ops: dict, idents: list[str], states: int, rounds: int) -> tuple[list[dict], bool]:
    proc = subprocess.run([str(exe), "time", str(states), str(rounds), *idents], capture_output=True, text=True)
    if proc.returncode not in (0, 1):
        raise SpatialError(f"{exe}: exit {proc.returncode}\n{proc.stderr}")
    if proc.stderr.strip():
        log(proc.stderr.strip())
    timed = json.loads(proc.stdout)
    rows = []
    for group, g in timed["groups"].items():
        ours_fn, pin_fn, computes, target = FUNCTIONS[group]
        pin_row = next(r for r in g["rows"] if r["id"] == g["reference"])
        for r in g["rows"]:
            row = {
                **r,
                "id": f"{r['id'].split('.')[0]}.{name}.{group}"
                + (f".{r['id'].split('.')[2]}" if r["id"].startswith("ours.") else ""),
                "group": f"spatial.{name}.{group}",
                "robot": name,
                "function": group,
                "computes": computes,
                "reference": f"pinocchio.{name}.{group}",
                "tolerance": g["tolerance"],
            }
            if r["id"].startswith("ours."):
                build = r["id"].split(".")[2]
                fn = ours_fn + ("_sc" if suite.vector_library(build) else "")
                row.update(
                    contender=f"ours: {name}_{ours_fn}",
                    build=BUILDS[build][1],
                    ops={
                        "count_ops": ops[fn]["folded" if "folded" in build else "params"],
                        "printed": ops[fn]["folded_printed" if "folded" in build else "params_printed"],
                        "of": f"{name}_{fn}",
                    },
                )
                t = VECTOR_TRIG_TARGET.get(group, target) if suite.vector_library(build) else target
                if t is not None:
                    row["target_pinocchio_over_ours"] = t
                if row["status"] == "ok" and pin_row["status"] == "ok":
                    row["pinocchio_over_ours"] = pin_row["cpu_ns"]["median"] / row["cpu_ns"]["median"]
            else:
                row.update(contender=f"Pinocchio {pin_fn}", build="model built in C++")
            rows.append(row)
    return rows, proc.returncode == 1


def _load_module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def python_rows(name: str, robot: Robot, gen: Path, batch: int, rounds: int, skipped: dict) -> tuple[list[dict], bool]:
    """numpy module (and cffi bindings, when they build) over a batch vs a loop over Pinocchio's bindings."""
    import numpy as np
    import pinocchio as pin

    model, fid = python_model(robot)
    data = model.createData()
    n = model.nv
    rng = np.random.default_rng(20240614)
    Q, DQ, X = rng.uniform(-np.pi, np.pi, (batch, n)), rng.uniform(-2, 2, (batch, n)), rng.uniform(-5, 5, (batch, n))
    qs, dqs, xs = list(Q), list(DQ), list(X)  # the rows, split outside the timing
    mods = {"numpy": _load_module(gen / "python" / f"{name}.py", f"bench_spatial_{name}")}
    try:
        # rebuilt when the C or the recipe (derive/bindings.py: flags, inlining limit) is newer
        lib = gen / "python" / f"lib{name}.so"
        sources = [*(gen / "c").glob(f"{name}*.[ch]"), ROOT / "derive" / "bindings.py"]
        if not lib.exists() or any(lib.stat().st_mtime < s.stat().st_mtime for s in sources):
            log(f"bench: spatial: python -m derive.bindings --out {gen} --robot {name}")
            suite.run([sys.executable, "-m", "derive.bindings", "--out", str(gen), "--robot", name], cwd=ROOT)
        mods["cffi"] = _load_module(gen / "python" / f"{name}_c.py", f"bench_spatial_{name}_c")
    except (RuntimeError, OSError, ImportError) as err:
        skipped[f"spatial.{name}.python cffi"] = f"python -m derive.bindings: {str(err).splitlines()[0]}"

    def pin_loop(group, copy=False):
        """The loop over the states (timed as written, no wrapper per call); copy: each result copied (the
        bindings return views of the one pinocchio.Data)."""
        if copy:
            return lambda: [python_reference(model, fid, group, q, v, x, data) for q, v, x in zip(qs, dqs, xs)]
        if group == "rnea":
            return lambda: [pin.rnea(model, data, q, v, a) for q, v, a in zip(qs, dqs, xs)]
        if group == "crba":
            return lambda: [pin.crba(model, data, q) for q in qs]
        if group == "aba":
            return lambda: [pin.aba(model, data, q, v, t) for q, v, t in zip(qs, dqs, xs)]
        if group == "jacobian":
            return lambda: [pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED) for q in qs]
        if group == "coriolis":
            return lambda: [pin.computeCoriolisMatrix(model, data, q, v) for q, v in zip(qs, dqs)]
        return lambda: [pin.computeGeneralizedGravity(model, data, q) for q in qs]

    def ours_batch(mod, group):
        f = getattr(mod, FUNCTIONS[group][0])
        if group in ("rnea", "aba"):
            return lambda: f(Q, DQ, X)
        if group == "coriolis":
            return lambda: f(Q, DQ)
        return lambda: f(Q)

    rows, failed = [], False
    for group, (ours_fn, pin_fn, computes, _) in FUNCTIONS.items():
        ref = np.array([r.flatten() for r in pin_loop(group, copy=True)()])
        mask = np.triu(np.ones((n, n), bool)).flatten() if group == "crba" else slice(None)
        entries = [
            (f"pinocchio.{name}.python.{group}", f"Pinocchio {pin_fn}", "Python loop over states", pin_loop(group), 0.0)
        ]
        for kind, mod in mods.items():
            got = np.asarray(ours_batch(mod, group)()).reshape(batch, -1)
            err = float(np.max(np.abs(got[:, mask] - ref[:, mask])) / np.max(np.abs(ref[:, mask])))
            label = "numpy module, one batched call" if kind == "numpy" else "cffi bindings, one batched C call"
            entries.append(
                (f"ours.{name}.python.{group}.{kind}", f"ours: {name}.{ours_fn}", label, ours_batch(mod, group), err)
            )
        live = [e for e in entries if e[4] <= CHECK_TOL]
        failed |= len(live) < len(entries)
        cpu = {e[0]: [] for e in entries}
        wall = {e[0]: [] for e in entries}
        for e in live:
            e[3]()  # warm-up
        for r in range(rounds):
            for k in range(len(live)):
                ident, _, _, f, _ = live[(k + r) % len(live)]
                c0, w0 = time.thread_time_ns(), time.perf_counter_ns()
                f()
                cpu[ident].append((time.thread_time_ns() - c0) / batch)
                wall[ident].append((time.perf_counter_ns() - w0) / batch)
        pin_median = statistics.median(cpu[entries[0][0]])
        for ident, contender, build, _, err in entries:
            row = {
                "id": ident,
                "group": f"spatial.{name}.python",
                "robot": name,
                "function": group,
                "contender": contender,
                "computes": computes,
                "build": build,
                "check": {group: err},
                "reference": entries[0][0],
                "tolerance": CHECK_TOL,
                "batch": batch,
            }
            if err <= CHECK_TOL:
                row.update(status="ok", cpu_ns=_spread(cpu[ident]), wall_ns={"median": statistics.median(wall[ident])})
                if ident.startswith("ours."):
                    row["pinocchio_over_ours"] = pin_median / row["cpu_ns"]["median"]
                    row["target_pinocchio_over_ours"] = PYTHON_TARGET
            else:
                row["status"] = f"differs from Pinocchio by {err:.3g} (beyond {CHECK_TOL:.0e}): not timed"
            rows.append(row)
    return rows, failed


# --- the part ------------------------------------------------------------------------------------------------


def run(
    states: int = 16384,
    rounds: int = 41,
    count_states: int = 1024,
    python_batch: int = 4096,
    python_rounds: int = 9,
    robots: tuple[str, ...] = tuple(ROBOTS),
    gen_root: Path | None = None,
    count: bool = True,
) -> tuple[list[dict], dict, dict, bool]:
    """(rows, info, skipped, failed): the spatial part of make bench."""
    opt = suite.OPT
    skipped: dict[str, str] = {}
    info: dict = {"spatial_states": states, "spatial_rounds": rounds, "spatial_python_batch": python_batch}
    vector = suite.vector_libraries(skipped, prefix="spatial ")
    count_opt = opt + (["-mno-avx512f"] if " avx512f" in Path("/proc/cpuinfo").read_text() else [])
    pool = ThreadPoolExecutor(max_workers=2)  # Pinocchio's object compiles while the robots generate
    pin_jobs = {"native": pool.submit(build_pinocchio, BUILD / "native", opt)}
    if count and count_opt != opt:
        pin_jobs["counted"] = pool.submit(build_pinocchio, BUILD / "counted", count_opt)
    rows: list[dict] = []
    failed = False
    try:
        gens = {}
        for name in robots:
            gens[name] = (gen_root.resolve() / name) if gen_root else generate(name, ROBOTS[name], BUILD / "gen")
        pin_obj = {k: j.result() for k, j in pin_jobs.items()}
        for name in robots:
            robot, gen = ROBOTS[name], gens[name]
            dof, ops = header_info(gen / "c" / f"{name}.h", name)
            _write_if_changed(BUILD / name / "pin_model.h", pin_model_header(name, robot))
            log(
                f"bench: spatial: building {name} (ours: "
                f"{', '.join(b for b in BUILDS if suite.vector_library(b) in (None, *vector))}; Pinocchio)"
            )
            try:
                exe = build_program(BUILD / name / "native", name, gen, dof, vector, pin_obj["native"], opt)
            except RuntimeError as err:
                raise SpatialError(f"{name}: build failed: {err}") from err
            worst = check_hand_built_model(exe, name, robot)
            info[f"spatial_{name}_model_check"] = worst
            idents = [f"pinocchio.{g}" for g in FUNCTIONS]
            for b in BUILDS:
                lib = suite.vector_library(b)
                if lib and lib not in vector:
                    continue
                for g, (fn, *_rest) in FUNCTIONS.items():
                    if lib and f"{fn}_sc" not in ops:
                        skipped[f"spatial ours.{name}.{g}.{b}"] = (
                            f"{name}_{fn} has no _sc twin: VECTOR_TRIG={lib} does not change it"
                        )
                        continue
                    idents.append(f"ours.{g}.{b}")
            log(f"bench: spatial: timing {name}, {len(idents)} contenders, {states} states x {rounds} rounds")
            got, f = c_rows(name, exe, ops, idents, states, rounds)
            for r in got:
                r["check"]["hand-built C++ model vs buildModelFromUrdf (Python)"] = worst
            failed |= f
            if count:
                try:
                    vexe = (
                        exe
                        if count_opt == opt
                        else build_program(
                            BUILD / name / "counted", name, gen, dof, vector, pin_obj["counted"], count_opt
                        )
                    )
                    ok_rows = [r for r in got if r["status"] == "ok"]
                    log(f"bench: spatial: callgrind {name}, {len(ok_rows)} contenders x {count_states} states")
                    counts = pool.map(lambda r: callgrind_count(vexe, exe_id(r), count_states), ok_rows)
                    for r, c in zip(ok_rows, counts):
                        r["instructions_per_call"] = c
                    info["spatial_instructions_flags"] = " ".join(count_opt)
                except (RuntimeError, FileNotFoundError) as err:
                    skipped[f"spatial {name} instructions_per_call"] = f"valgrind: {str(err).splitlines()[0]}"
            rows += got
            log(f"bench: spatial: Python rows of {name}, batch {python_batch} x {python_rounds} rounds")
            py, f = python_rows(name, robot, gen, python_batch, python_rounds, skipped)
            rows += py
            failed |= f
    finally:
        pool.shutdown(wait=True)
    return rows, info, skipped, failed


# --- the table -----------------------------------------------------------------------------------------------


def table(rows: list[dict]) -> str:
    lines = []
    robots = list(dict.fromkeys(r["robot"] for r in rows if r["group"].startswith("spatial.")))
    for name in robots:
        c = [r for r in rows if r["group"].startswith(f"spatial.{name}.") and not r["group"].endswith(".python")]
        py = [r for r in rows if r["group"] == f"spatial.{name}.python"]
        if c:
            lines += [
                "",
                f"spatial: {name}, per state (ns, thread CPU median [min, max]; wall median); "
                "pin/ours = Pinocchio's median over the row's (target)",
                f"  {'function':<9s} {'contender':<32s} {'build':<26s} {'ops':>5s} {'median':>8s} {'[min, max]':>17s} "
                f"{'wall':>8s} {'pin/ours':>8s} {'target':>6s} {'Ir/call':>7s}",
            ]
            for r in c:
                lines.append(_line(r, r["function"], r["contender"]))
        if py:
            lines += [
                "",
                f"spatial: {name}, Python, per state of a batch of {py[0]['batch']} (ns, thread CPU median [min, max]; wall)",
                f"  {'function':<9s} {'contender':<32s} {'build':<26s} {'ops':>5s} {'median':>8s} {'[min, max]':>17s} "
                f"{'wall':>8s} {'pin/ours':>8s} {'target':>6s} {'Ir/call':>7s}",
            ]
            for r in py:
                lines.append(_line(r, r["function"], r["contender"]))
    return "\n".join(lines)


def _line(r: dict, function: str, contender: str) -> str:
    ops = f"{r['ops']['count_ops']:5d}" if r.get("ops") else f"{'-':>5s}"
    head = f"  {function:<9.9s} {contender:<32.32s} {r.get('build', ''):<26.26s} {ops}"
    if r["status"] != "ok":
        return f"{head} {r['status'][:80]}"
    t = r["cpu_ns"]
    rng = f"[{t['min']:.0f}, {t['max']:.0f}]"
    ratio = f"{r['pinocchio_over_ours']:7.2f}x" if "pinocchio_over_ours" in r else f"{'':8s}"
    target = f"{r['target_pinocchio_over_ours']:5.0f}x" if "target_pinocchio_over_ours" in r else f"{'':6s}"
    ir = f"{r['instructions_per_call']:7.0f}" if r.get("instructions_per_call") else f"{'-':>7s}"
    return f"{head} {t['median']:8.1f} {rng:>17s} {r['wall_ns']['median']:8.1f} {ratio} {target} {ir}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--states", type=int, default=16384)
    ap.add_argument("--rounds", type=int, default=41)
    ap.add_argument("--count-states", type=int, default=1024)
    ap.add_argument("--no-count", action="store_true", help="no callgrind instructions per call")
    ap.add_argument("--python-batch", type=int, default=4096)
    ap.add_argument("--python-rounds", type=int, default=9)
    ap.add_argument("--robot", choices=tuple(ROBOTS), action="append")
    ap.add_argument("--gen-dir", type=Path, help="use code already generated in DIR/<robot> (skips python -m derive)")
    ap.add_argument("--out", type=Path, default=BUILD / "results.json")
    args = ap.parse_args(argv)
    try:
        rows, info, skipped, failed = run(
            args.states,
            args.rounds,
            args.count_states,
            args.python_batch,
            args.python_rounds,
            tuple(args.robot or ROBOTS),
            args.gen_dir,
            not args.no_count,
        )
    except SpatialError as err:
        print(f"spatial: {err}", file=sys.stderr)
        return 1
    print(table(rows))
    for what, why in skipped.items():
        print(f"skipped {what}: {why}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"machine": info, "skipped": skipped, "rows": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
