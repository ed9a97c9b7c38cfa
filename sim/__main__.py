"""python -m sim run SCENARIO.yaml --out DIR [--generated GEN] | python -m sim report --out DIR
   | python -m sim build (--robot-file FILE | --generated GEN [--robot NAME]) [--native 0|1] [--copy-to PATH]

run     simulate one scenario; write DIR/trajectory.csv and DIR/figure.png
        (--generated GEN: the robot's generated code is in GEN, e.g. from
        `python -m derive --robot FILE --out GEN`; default: generated/ when it
        holds this robot, else generated once into the build cache)
report  simulate every scenario in sim/scenarios; write per-run folders,
        DIR/summary.json and DIR/index.html
build   build (or find in the cache) a robot's loop library and print its path;
        what `make sim-lib` runs (sim/build.py)
DIR is checked before the simulation starts, and written in one transaction
that replaces or removes only the files this command wrote there before (its
manifest DIR/.armgen/sim-run.json or sim-report.json; see armgen/output.py);
--force writes into a folder holding other files, never replacing them.
Errors are one line on stderr (exit status 2); nothing is written then.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from armgen.output import OutputError, OutputFolder
from armgen.yaml_input import InputFileError

from .api import GeneratedCodeError
from .native import SimulationError
from .scenario import ScenarioError

FORCE_HELP = (
    "write into a folder holding other files, or a protected one (the repository, the current or "
    "home directory); files this command did not write are still never replaced or removed"
)


def _run(args) -> int:
    from .plots import save_figure
    from .run import simulate
    from .scenario import load_scenario
    from .trajectory import write_csv

    scenario = load_scenario(args.scenario, args.generated)
    folder = OutputFolder(args.out, "sim-run", tool="python -m sim run", force=args.force)
    result = simulate(scenario)
    out = Path(args.out)
    kept = result.trajectory.every(scenario.output_every)
    with folder.transaction() as tx:  # both files, or neither
        write_csv(kept, tx.path("trajectory.csv"))
        save_figure(scenario, result.gains, kept, tx.path("figure.png"))
    print(
        f"{scenario.name}: {scenario.n_steps} steps in {result.wall_seconds * 1e3:.1f} ms; "
        f"wrote {out / 'trajectory.csv'} ({kept.t.size} rows), {out / 'figure.png'}"
    )
    return 0


def _report(args) -> int:
    from .report import make_report

    make_report(args.out, workers=args.jobs, force=args.force)
    return 0


def _build(args) -> int:
    from derive.robot import load_robot

    from . import api, build

    if args.copy_to and (problem := build.copy_target_problem(Path(args.copy_to))):  # before any work
        raise GeneratedCodeError(f"{args.copy_to}: --copy-to: {problem}")
    if args.robot_file:
        robot = load_robot(args.robot_file)
        folder = api.generated_folder(robot, args.generated)
        name = robot.name
    else:
        if not args.generated:
            raise GeneratedCodeError("python -m sim build: give --robot-file FILE or --generated DIR")
        folder = Path(args.generated)
        names = sorted(p.stem for p in (folder / "api").glob("*.json"))
        name = args.robot or (names[0] if len(names) == 1 else None)
        if name is None:
            raise GeneratedCodeError(
                f"{folder / 'api'}: holds {len(names)} robots ({', '.join(names) or 'none'}); name one with --robot"
            )
    native = None if args.native is None else args.native == "1"
    lib = build.build_library(api.read(folder, name), native=native).path
    if args.copy_to:
        build.copy_if_changed(lib, Path(args.copy_to))
    print(lib)
    return 0


def main(argv=None, prog: str = "python -m sim") -> int:
    from armgen.cli import SCHEMA_HINT

    ap = argparse.ArgumentParser(
        prog=prog, description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="simulate one scenario", epilog=SCHEMA_HINT)
    p_run.add_argument("scenario", help="scenario file (YAML)")
    p_run.add_argument("--out", required=True, help="output directory")
    p_run.add_argument("--force", action="store_true", help=FORCE_HELP)
    p_run.add_argument(
        "--generated",
        metavar="GEN",
        help="folder of the robot's generated code (python -m derive "
        "--out GEN); default: generated/ when it holds this robot, else generated once into the "
        "build cache",
    )
    p_run.set_defaults(func=_run)
    p_rep = sub.add_parser("report", help="simulate every scenario and write the report", epilog=SCHEMA_HINT)
    p_rep.add_argument("--out", default="report", help="output directory (default: report)")
    p_rep.add_argument("--jobs", type=int, default=2, help="processes writing figures (default 2)")
    p_rep.add_argument("--force", action="store_true", help=FORCE_HELP)
    p_rep.set_defaults(func=_report)
    p_bld = sub.add_parser("build", help="build a robot's loop library (cached by content hash)")
    p_bld.add_argument("--robot-file", help="robot file (YAML); generated into the cache unless generated/ holds it")
    p_bld.add_argument("--generated", metavar="GEN", help="folder of the robot's generated code")
    p_bld.add_argument("--robot", help="robot name in GEN (needed when GEN holds several)")
    p_bld.add_argument(
        "--native",
        choices=("0", "1"),
        help="1: -march=native with FMA; 0: portable -O2 "
        "(default: SIM_NATIVE, else native where the compiler takes it)",
    )
    p_bld.add_argument("--copy-to", help="also copy the library there (only when its bytes changed)")
    p_bld.set_defaults(func=_build)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, InputFileError, SimulationError, OutputError, GeneratedCodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. an output path that is a file or not writable
        print(f"error: {exc.filename or getattr(args, 'out', '')}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
