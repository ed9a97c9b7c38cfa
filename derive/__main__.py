"""python -m derive --robot FILE: validate a robot file and derive its model."""
from __future__ import annotations

import argparse
import sys
import time

from .model import derive_model
from .robot import RobotFileError, load_robot


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--robot", default="robots/planar3.yaml", help="robot file (YAML)")
    args = ap.parse_args(argv)
    try:
        robot = load_robot(args.robot)
    except RobotFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"robot {robot.name}: {robot.dof} links from {robot.source}")
    t0 = time.perf_counter()
    derive_model(robot.dof, log=lambda name, dt: print(f"  {name:<16s}{dt * 1e3:9.1f} ms"))
    print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
