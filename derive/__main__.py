"""python -m derive [--robot FILE] [--out DIR]: validate a robot file, derive
its model and generate C, numpy and CasADi code into DIR (atomically: a failed
run leaves DIR untouched). Defaults regenerate the report's arm into generated/."""
from __future__ import annotations

import argparse
import sys
import time

from .robot import RobotFileError, load_robot


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--robot", default="robots/planar3.yaml", help="robot file (YAML)")
    ap.add_argument("--out", default="generated", help="output folder, replaced as a whole (default: generated)")
    args = ap.parse_args(argv)
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .codegen.generate import generate     # after validation: a bad file fails fast
    print(f"robot {robot.name}: {robot.dof} links from {robot.source}")
    t0 = time.perf_counter()
    generate(robot, args.out, log=lambda name, dt: print(f"  {name:<16s}{dt * 1e3:9.1f} ms", flush=True))
    print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
