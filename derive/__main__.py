"""python -m derive [--robot FILE] [--out DIR]: validate a robot file, derive
its model and generate C, numpy and CasADi code into DIR (atomically: a failed
run leaves DIR untouched). Defaults regenerate the report's arm into generated/.
With --robot and no --out it only validates and derives (printing the stage
times), so trying another robot file never overwrites the checked-in code."""
from __future__ import annotations

import argparse
import sys
import time

from .model import derive_model
from .robot import RobotFileError, load_robot

DEFAULT_ROBOT = "robots/planar3.yaml"
DEFAULT_OUT = "generated"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--robot", default=None, help=f"robot file (YAML; default {DEFAULT_ROBOT})")
    ap.add_argument("--out", default=None,
                    help=f"output folder (default: {DEFAULT_OUT} for the default robot; "
                         "with --robot alone nothing is written)")
    args = ap.parse_args(argv)
    if args.robot is None:
        args.robot = DEFAULT_ROBOT
        args.out = args.out or DEFAULT_OUT
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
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
    from .codegen.generate import generate     # after validation: a bad file fails fast
    generate(robot, args.out, log=log)
    print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
