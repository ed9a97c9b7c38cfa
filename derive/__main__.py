"""python -m derive [--robot FILE] [--out DIR] [--force]: validate a robot file,
derive its model and generate C, numpy and CasADi code into DIR, in one
transaction that replaces or removes only the files of this robot's manifest
(DIR/.armgen/derive-<name>.json; see armgen/output.py): a failed run leaves DIR
as it was. DIR is checked before the derivation starts. Defaults regenerate the
report's arm into generated/. With --robot and no --out it only validates and
derives (printing the stage times), so trying another robot file never
overwrites the checked-in code."""

from __future__ import annotations

import argparse
import sys
import time

from armgen.cli import SCHEMA_HINT
from armgen.output import OutputError, OutputFolder
from armgen.paths import CHECKOUT, resource

from .cost import admit
from .model import derive_model
from .robot import RobotFileError, load_robot

# The report's arm, and (in a checkout) the repository's generated/; never relative to the cwd.
DEFAULT_ROBOT = resource("robots/planar3.yaml")
DEFAULT_OUT = CHECKOUT / "generated" if CHECKOUT is not None else None


def main(argv=None, prog: str = "python -m derive") -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__, epilog=SCHEMA_HINT)
    ap.add_argument("--robot", default=None, help="robot file (YAML; default: the report's arm, robots/planar3.yaml)")
    ap.add_argument(
        "--out",
        default=None,
        help="output folder (default, for the default robot run from a checkout: the repository's "
        "generated/; with --robot alone nothing is written)",
    )
    ap.add_argument(
        "--force",
        action="store_true",
        help="write into a folder holding other files, or a protected one (the repository, the "
        "current or home directory); files no manifest of this robot lists are still never "
        "replaced or removed",
    )
    ap.add_argument(
        "--allow-slow",
        action="store_true",
        help="run even when the estimated time is over 10 minutes (docs/derivation_cost.md)",
    )
    args = ap.parse_args(argv)
    if args.robot is None:
        args.robot = str(DEFAULT_ROBOT)
        args.out = args.out or (str(DEFAULT_OUT) if DEFAULT_OUT is not None else None)
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not admit(robot, generate=args.out is not None, allow_slow=args.allow_slow):
        return 2
    folder: OutputFolder | None = None
    if args.out is not None:
        from .codegen.generate import output_folder

        try:
            folder = output_folder(robot, args.out, args.force)  # before the derivation: it takes seconds
        except OutputError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    print(f"robot {robot.name}: {robot.dof} links from {robot.source}")
    log = lambda name, dt: print(f"  {name:<16s}{dt * 1e3:9.1f} ms", flush=True)  # noqa: E731
    t0 = time.perf_counter()
    if args.out is None:
        derive_model(robot.dof, log=log)
        print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
        print("derived only; pass --out DIR to generate code")
        return 0
    from .codegen.generate import generate

    assert folder is not None
    try:
        generate(robot, folder, log=log)
    except OutputError as exc:  # e.g. a file of another robot where ours would go
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
