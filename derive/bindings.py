"""python -m derive.bindings --out DIR: build the C bindings' shared library of a robot generated in DIR.

For each robot generated in DIR (``DIR/api/<robot>.json``; ``--robot NAME`` picks one), the C in
``DIR/c/`` is compiled into ``DIR/python/lib<robot>.so``, beside ``DIR/python/<robot>_c.py``, which
loads it from there by default. The library is written through armgen.output as owner
``bindings-<robot>`` (``DIR/.armgen/bindings-<robot>.json``), so a later ``python -m derive --out DIR``
keeps it and the folder's manifest rules hold. ``make bindings`` runs this command; the tests build
their libraries with :func:`recipe` and :func:`command`: the compile flags live here only.

The library is host-only (Python loads it on the machine that built it). With GCC on x86-64 glibc
(libmvec present) it is the SIMD unity build of ``<robot>_batch.c`` (see that file's head):
-march=native selects the widest vector sin/cos this CPU runs (AVX-512: 8 states per call);
-fno-builtin-{sin,cos}{,f} keeps GCC from fusing sin and cos into sincos, which has no vector
variant; -fno-semantic-interposition and the inlining limit let every per-state function inline
into its batch loop (-fPIC alone forbids it); -ffp-contract=off (also -std=c99's default) keeps the
arithmetic the portable build's. Only sin/cos differ: libmvec, <= 4 ulp. Elsewhere (or --simd 0)
it is the portable build of ``<robot>.c`` and ``<robot>_batch.c``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from armgen.output import OutputError, OutputFolder

TOOL = "python -m derive.bindings"
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Wdouble-promotion", "-Wshadow", "-Werror"]
PORTABLE = [*STRICT, "-O2", "-fPIC"]
SIMD = [
    "-O3",
    "-march=native",
    "-ffp-contract=off",
    "-fno-math-errno",
    "-fno-builtin-sin",
    "-fno-builtin-cos",
    "-fno-builtin-sinf",
    "-fno-builtin-cosf",
    "-fno-semantic-interposition",
    # A spatial arm's larger functions (the Panda's inverse dynamics, forward dynamics, Coriolis matrix)
    # inline into their batch loops, and are vectorised, only above GCC's default limit: at 1,000 insns
    # each state was one scalar call (Panda inverse dynamics 435 ns per state; at 20,000: 90 ns). The
    # planar arms' library is the same at either limit; the Panda's compiles in 53 s instead of 30.
    "--param",
    "max-inline-insns-auto=20000",
]


class BindingsError(Exception):
    """A folder or robot the command cannot build for; the message is one line: PATH: OPTION: PROBLEM."""


def _probe(cmd: list[str], stdin: str | None = None) -> str:
    try:
        proc = subprocess.run(cmd, input=stdin, capture_output=True, text=True, timeout=60)
    except OSError:
        return ""
    return proc.stdout.strip() if proc.returncode == 0 else ""


@cache
def simd_available(cc: str = "gcc") -> bool:
    """GCC (not clang, which also answers to gcc options) targeting x86-64 glibc, with libmvec."""
    machine = _probe([cc, "-dumpmachine"])
    libmvec = _probe([cc, "-print-file-name=libmvec.so"])
    is_gcc = "__clang__" in _probe([cc, "-E", "-P", "-"], "__clang__\n")  # clang expands it to 1
    return machine.startswith("x86_64-") and machine.endswith("-gnu") and libmvec not in ("", "libmvec.so") and is_gcc


@dataclass(frozen=True)
class Recipe:
    """How one robot's bindings library is compiled: cc cflags -shared -o OUT sources ldlibs."""

    cc: str
    simd: bool
    cflags: tuple[str, ...]
    sources: tuple[str, ...]  # paths relative to the generated folder
    ldlibs: tuple[str, ...]


def recipe(api: dict, cc: str = "gcc", simd: bool | None = None) -> Recipe:
    """The recipe for the robot of manifest ``api`` (DIR/api/<robot>.json); simd None: where available."""
    files = api["files"]
    if simd is None:
        simd = simd_available(cc)
    if simd:  # the unity build: <robot>_batch.c includes <robot>.c
        flags = [f for f in PORTABLE if f != "-O2"] + SIMD + [f"-D{api['robot'].upper()}_BATCH_SIMD"]
        return Recipe(cc, True, tuple(flags), (files["c_batch_source"],), ("-lm", "-lmvec"))
    return Recipe(cc, False, tuple(PORTABLE), (files["c_source"], files["c_batch_source"]), ("-lm",))


def command(rec: Recipe, folder: Path, out: Path, api: dict, real: str = "double", extra=()) -> list[str]:
    """The compiler command building the library of ``folder``'s robot into ``out``."""
    real_flags = [] if real == "double" else [f"-D{api['c']['real_macro']}={real}"]
    return [
        rec.cc,
        *rec.cflags,
        *extra,
        *real_flags,
        "-shared",
        "-o",
        str(out),
        *(str(Path(folder) / s) for s in rec.sources),
        *rec.ldlibs,
    ]


def library_path(api: dict) -> str:
    """Where the bindings look for their library: beside <robot>_c.py (relative to the folder)."""
    bindings = Path(api["files"]["bindings"])
    return (bindings.parent / f"lib{api['robot']}.so").as_posix()


def read_apis(folder: Path, robots=None, option: str = "--out") -> list[dict]:
    """The manifests of the robots generated in folder (all, or those named)."""
    api_dir = Path(folder) / "api"
    found = {}
    for path in sorted(api_dir.glob("*.json")) if api_dir.is_dir() else []:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise BindingsError(
                f"{path}: <file>: not an API manifest ({exc}); regenerate with python -m derive"
            ) from None
        found[doc.get("robot", path.stem)] = doc
    if not found:
        raise BindingsError(
            f"{folder}: {option}: holds no generated robot (no api/<robot>.json); generate one "
            "first: python -m derive --robot FILE --out DIR"
        )
    for name in robots or ():
        if name not in found:
            raise BindingsError(f"{folder}: --robot: no robot {name!r} generated here (found: {', '.join(found)})")
    return [found[n] for n in (robots or found)]


def build(folder, robots=None, cc: str = "gcc", simd: bool | None = None, force: bool = False, log=print) -> list[Path]:
    """Compile each robot's library into folder/python/ in its own transaction; returns the paths."""
    folder = Path(folder)
    built = []
    for api in read_apis(folder, robots):
        for rel in api["files"]["c_source"], api["files"]["c_batch_source"], api["files"]["bindings"]:
            if not (folder / rel).is_file():
                raise BindingsError(f"{folder / rel}: <file>: missing; regenerate with python -m derive --out {folder}")
        out = OutputFolder(folder, f"bindings-{api['robot']}", tool=TOOL, force=force)
        rec = recipe(api, cc, simd)
        rel = library_path(api)
        with out.transaction() as tx:
            cmd = command(rec, folder, tx.path(rel), api)
            log(" ".join(cmd).replace(str(tx.root), "<stage>"))
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True)
            except OSError as exc:
                raise BindingsError(f"{rec.cc}: --cc: cannot run the compiler: {exc.strerror or exc}") from None
            if proc.returncode != 0:
                raise subprocess.CalledProcessError(proc.returncode, cmd, proc.stdout, proc.stderr)
        built.append(folder / rel)
    return built


def main(argv=None, prog: str = TOOL) -> int:
    from armgen.cli import SCHEMA_HINT

    ap = argparse.ArgumentParser(
        prog=prog, description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--out", required=True, metavar="DIR", help="a folder python -m derive generated into")
    ap.add_argument(
        "--robot",
        action="append",
        metavar="NAME",
        help="only this robot (repeatable; default: every robot of DIR/api/)",
    )
    ap.add_argument("--cc", default="gcc", help="the C compiler (default gcc)")
    ap.add_argument(
        "--simd",
        choices=("auto", "0", "1"),
        default="auto",
        help="1: the SIMD build, 0: the portable build, auto (default): SIMD where available",
    )
    ap.add_argument("--print", action="store_true", help="print the compiler commands, build nothing")
    ap.add_argument(
        "--force",
        action="store_true",
        help="as python -m derive --force: write into a folder holding other files, or a protected one",
    )
    args = ap.parse_args(argv)
    simd = None if args.simd == "auto" else args.simd == "1"
    try:
        if args.print:
            for api in read_apis(Path(args.out), args.robot):
                rec = recipe(api, args.cc, simd)
                print(" ".join(command(rec, Path(args.out), Path(args.out) / library_path(api), api)))
            return 0
        for path in build(args.out, args.robot, args.cc, simd, args.force):
            print(f"wrote {path}")
    except (BindingsError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except subprocess.CalledProcessError as exc:
        print(
            f"{exc.stdout}{exc.stderr}error: the compiler failed ({exc.returncode}): nothing written", file=sys.stderr
        )
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
