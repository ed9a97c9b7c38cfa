"""Builds a robot's loop library, cached by content hash: the one place of its compile flags.

libsim_<robot>.so = sim/csrc/sim_loop.c compiled with the robot's generated
C: the parameter build (<robot>.c), the batch entry points (<robot>_batch.c)
and the folded build (<robot>.c with <NAME>_FOLD_PARAMS, its _sc functions
renamed <fn>_folded and every other global made local, so both builds link
into one library; sim_loop.c calls it when a run's parameters are the robot
file's). The functions to fold and the -DSIM_HAS_<fn> of sim_loop.c come from
the manifest, and so does -DSIM_SPATIAL for a spatial arm (a URDF chain: 3-D task, sim_loop.h).

Cache: <cache>/<robot>-<hash12>/libsim_<robot>.so beside build.json (flags,
compiler, each source's sha256), hash12 = the first 12 hex digits of sha256
over this file (the recipe), the loop's sources, the generated files it
compiles, the flags and the compiler's and objcopy's --version. A build runs in
a temporary sibling folder renamed into place when complete, so a concurrent
or failed build leaves no half-written library; the first of two concurrent
builds to finish wins. A library in the cache is never rebuilt or touched.

Flags: the library is host-only (the Python that builds it loads it), so it
is built for this CPU where the compiler takes -march=native, with fused
multiply-add contraction: a step is one long chain of dependent multiply-adds
(each RK4 stage waits on the previous stage's forward dynamics), and an FMA
halves a multiply-add's latency (the wall row of `make sim-bench` went from
283 to 235 ns a step). It changes results at rounding level only. native=False
(SIM_NATIVE=0) gives the portable -O2 build. No -ffast-math: the loop's NaN/Inf
checks rely on IEEE semantics. sim_loop.c builds with -Werror; the generated
files keep the codegen's own warning policy.

A spatial arm's generated C is large (the Panda's panda.c is 4.3 MB of
straight-line code) and compiled twice (the parameter and the folded build):
gcc takes ~100 s for it at -O3 -march=native, ~30 s at -O1 or -Og and 2.6 s at
-O0 (measured on this 2-core machine), while a step at -O0 costs only about
twice -O1's (the Panda's 2000-step run: 6.8 ms against 3.8 ms). So its model
objects are compiled at -O0 (SPATIAL_MODEL_OPT, the rest of the flags
unchanged): first use costs seconds, not minutes. sim_loop.c keeps the flags above.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

from armgen.paths import CHECKOUT, build_root

from .api import CACHE_DIR, Api, GeneratedCodeError

CSRC = Path(__file__).resolve().parent / "csrc"
LOOP_SOURCES = (CSRC / "sim_loop.c", CSRC / "sim_loop.h", CSRC / "stage_trig.h")
# The generated files compiled or included, by manifest key.
GENERATED_KEYS = ("c_header", "c_source", "c_batch_header", "c_batch_source", "c_api_header")
CC = os.environ.get("SIM_CC", "gcc")
OBJCOPY = os.environ.get("SIM_OBJCOPY", "objcopy")
PORTABLE_FLAGS = ("-std=c11", "-O2", "-fPIC", "-Wall", "-Wextra")
NATIVE_FLAGS = ("-std=c11", "-O3", "-march=native", "-ffp-contract=fast", "-fPIC", "-Wall", "-Wextra")
SPATIAL_MODEL_OPT = "-O0"  # a spatial arm's generated model objects (see the module doc)


class BuildError(GeneratedCodeError):
    """The loop library could not be built; one line."""


@dataclass(frozen=True)
class Build:
    path: Path  # the library
    flags: tuple[str, ...]
    built: bool  # compiled by this call (False: found in the cache)


@functools.cache
def native_supported(cc: str = CC) -> bool:
    """Whether cc takes -march=native (probed once per process)."""
    try:
        proc = subprocess.run(
            [cc, "-march=native", "-x", "c", "-c", "-o", os.devnull, "-"],
            input="int x;",
            capture_output=True,
            text=True,
        )
    except OSError:
        return False
    return proc.returncode == 0


def use_native(native: bool | None = None) -> bool:
    """native as given, else SIM_NATIVE from the environment (0 or 1), else where the compiler allows it."""
    if native is None:
        env = os.environ.get("SIM_NATIVE", "")
        if env not in ("", "0", "1"):
            raise BuildError(f"SIM_NATIVE: expected 0 or 1, got {env!r}")
        native = native_supported() if env == "" else env == "1"
    return bool(native)


def flags(native: bool | None = None) -> tuple[str, ...]:
    return NATIVE_FLAGS if use_native(native) else PORTABLE_FLAGS


@functools.cache
def _tool_identity(tool: str) -> str:
    try:
        proc = subprocess.run([tool, "--version"], capture_output=True, text=True)
    except OSError as exc:
        raise BuildError(f"{tool}: cannot run it to build the simulator's loop: {exc.strerror}") from None
    return f"{shutil.which(tool) or tool}: {proc.stdout.splitlines()[0] if proc.stdout else ''}"


def _sources(api: Api) -> list[Path]:
    return [Path(__file__).resolve(), *LOOP_SOURCES, *(api.file(key) for key in GENERATED_KEYS)]


def build_key(api: Api, cflags: tuple[str, ...]) -> tuple[str, dict]:
    """(hash12, the record of what it covers) for this robot's library."""
    h = hashlib.sha256()
    record = {
        "robot": api.robot,
        "generated": str(api.folder),
        "flags": list(cflags),
        "compiler": _tool_identity(CC),
        "objcopy": _tool_identity(OBJCOPY),
        "sources": {},
    }
    for path in _sources(api):
        try:
            data = path.read_bytes()
        except OSError as exc:
            raise BuildError(f"{path}: cannot read it to build the simulator's loop: {exc.strerror}") from None
        record["sources"][path.name] = hashlib.sha256(data).hexdigest()
        h.update(path.name.encode() + b"\0" + data + b"\0")
    h.update(json.dumps([record["flags"], record["compiler"], record["objcopy"]]).encode())
    return h.hexdigest()[:12], record


def library_folder(api: Api, native: bool | None = None, cache: Path = CACHE_DIR) -> Path:
    return Path(cache) / f"{api.robot}-{build_key(api, flags(native))[0]}"


def model_flags(api: Api, cflags: tuple[str, ...]) -> tuple[str, ...]:
    """The flags of the generated model objects: cflags, at SPATIAL_MODEL_OPT for a spatial arm."""
    if not api.spatial:
        return cflags
    return tuple(SPATIAL_MODEL_OPT if f.startswith("-O") else f for f in cflags)


def _commands(api: Api, cflags: tuple[str, ...], out: Path) -> tuple[list[list[str]], list[str], list[str]]:
    """(compile commands, objcopy command, link command) writing into out."""
    r, gen_c = api.robot, api.file("c_header").parent
    cc = [CC, *cflags, f"-I{gen_c}"]
    model_cc = [CC, *(model_flags(api, cflags)), f"-I{gen_c}"]
    has = [f"-DSIM_HAS_{name}" for name in api.functions]
    folded = [f["sincos"] for f in api.data["functions"] if f["sincos"]]
    if not folded:
        raise BuildError(f"{api.manifest_path}: no _sc functions to fold")
    compiles = [
        [
            *cc,
            "-Werror",
            f"-I{CSRC}",
            f"-DSIM_ROBOT={r}",
            f"-DSIM_NAME={r.upper()}",
            f'-DSIM_ROBOT_HEADER="{api.file("c_header").name}"',
            f'-DSIM_API_HEADER="{api.file("c_api_header").name}"',
            *has,
            *(["-DSIM_SPATIAL"] if api.spatial else []),
            "-c",
            str(CSRC / "sim_loop.c"),
            "-o",
            str(out / "sim_loop.o"),
        ],
        [*model_cc, "-c", str(api.file("c_source")), "-o", str(out / "model.o")],
        [*model_cc, "-c", str(api.file("c_batch_source")), "-o", str(out / "model_batch.o")],
        [
            *model_cc,
            f"-D{api.data['c']['fold_macro']}",
            *(f"-D{f}={f}_folded" for f in folded),
            "-c",
            str(api.file("c_source")),
            "-o",
            str(out / "model_folded_all.o"),
        ],
    ]
    objcopy = [
        OBJCOPY,
        *(f"--keep-global-symbol={f}_folded" for f in folded),
        str(out / "model_folded_all.o"),
        str(out / "model_folded.o"),
    ]
    link = [
        CC,
        "-shared",
        "-o",
        str(out / f"libsim_{r}.so"),
        *(str(out / o) for o in ("sim_loop.o", "model.o", "model_folded.o", "model_batch.o")),
        "-lm",
    ]
    return compiles, objcopy, link


def _first_error(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    return next((line for line in lines if "error" in line), lines[0] if lines else "no output").strip()


def _check(proc_or_result, what: str) -> None:
    if proc_or_result.returncode != 0:
        raise BuildError(f"{what}: building the simulator's loop failed: {_first_error(proc_or_result.stderr)}")


def build_library(api: Api, native: bool | None = None, cache: Path = CACHE_DIR) -> Build:
    """The loop library of api's robot, from the cache or compiled into it."""
    cflags = flags(native)
    key, record = build_key(api, cflags)
    folder = Path(cache) / f"{api.robot}-{key}"
    lib = folder / f"libsim_{api.robot}.so"
    if lib.exists():
        return Build(lib, cflags, built=False)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{folder.name}-", dir=folder.parent))
    try:
        compiles, objcopy, link = _commands(api, cflags, tmp)
        # The four objects are independent: compile them side by side.
        procs = [
            (cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)) for cmd in compiles
        ]
        results = [(cmd, proc, proc.communicate()) for cmd, proc in procs]
        for cmd, proc, (_, err) in results:
            if proc.returncode != 0:
                raise BuildError(
                    f"{cmd[cmd.index('-c') + 1]}: building the simulator's loop failed: {_first_error(err)}"
                )
        _check(subprocess.run(objcopy, capture_output=True, text=True), OBJCOPY)
        _check(subprocess.run(link, capture_output=True, text=True), "link")
        for obj in tmp.glob("*.o"):
            obj.unlink()
        record["commands"] = compiles + [objcopy, link]
        (tmp / "build.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        tmp.chmod(0o755)  # mkdtemp's 0700 otherwise
        try:
            os.rename(tmp, folder)
        except OSError:
            if not lib.exists():  # not a concurrent build that finished first
                raise
            return Build(lib, cflags, built=False)
        return Build(lib, cflags, built=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def build_record(lib: Path) -> dict:
    """build.json beside a cached library: flags, compiler, sources' sha256, commands."""
    return json.loads((Path(lib).parent / "build.json").read_text(encoding="utf-8"))


def copy_target_problem(target: Path) -> str | None:
    """Why target may not receive a copy (None: it may): only a file inside armgen's own build folders
    (armgen/paths.build_root(), the checkout's build/) is the tool's to replace."""
    real = Path(target).resolve()
    roots = list(dict.fromkeys([build_root().resolve()] + ([(CHECKOUT / "build").resolve()] if CHECKOUT else [])))
    if not any(real.is_relative_to(root) for root in roots):
        return (
            f"must lie inside armgen's build folder ({' or '.join(str(r) for r in roots)}): it replaces the file there"
        )
    if real.is_dir():
        return "is a folder"
    return None


def copy_if_changed(lib: Path, target: Path) -> bool:
    """Copy lib to target (for make's prerequisites, inside armgen's build folder: copy_target_problem)
    unless it holds the same bytes already, so its mtime changes only with the library; via a temporary
    name and a rename."""
    target = Path(target)
    problem = copy_target_problem(target)
    if problem:
        raise GeneratedCodeError(f"{target}: --copy-to: {problem}")
    if target.exists() and target.read_bytes() == Path(lib).read_bytes():
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.tmp-{os.getpid()}")
    shutil.copyfile(lib, tmp)
    os.replace(tmp, target)
    return True
