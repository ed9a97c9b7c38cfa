"""python -m firmware [--robot FILE] [--generated DIR] [--scenario S] [--build B] [--max-steps N]:
the generated controller of a robot built for a Cortex-M4F, run under QEMU on a recorded closed loop
and compared with the host's double precision (the `make firmware` check).

Without options: the report's arm from generated/, Task 10's wall run, build/firmware/. With --robot
and --generated: a robot generated into DIR (python -m derive --robot FILE --out DIR), its scenario
(a run with the momentum observer, K_I), built into B; nothing outside B is written. The build runs
the make rules of mk/firmware.mk (the ARM toolchain and QEMU: .ci/apt-packages.txt), so it needs a
source checkout of armgen.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from armgen.cli import SCHEMA_HINT
from armgen.paths import CHECKOUT


def make_command(args) -> list[str]:
    cmd = ["make", "-C", str(CHECKOUT), "--no-print-directory", "firmware"]
    if args.robot:
        cmd.append(f"ROBOT={Path(args.robot).resolve()}")
    if args.generated:
        cmd.append(f"FW_GEN_DIR={Path(args.generated).resolve() / 'c'}")
    if args.scenario:
        cmd.append(f"FW_SCENARIO={Path(args.scenario).resolve()}")
    if args.build:
        cmd.append(f"FW_BUILD={Path(args.build).resolve()}")
    if args.max_steps is not None:
        cmd.append(f"FW_MAX_STEPS={args.max_steps}")
    return cmd


def main(argv=None, prog: str = "python -m firmware") -> int:
    ap = argparse.ArgumentParser(
        prog=prog, description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--robot", metavar="FILE", help="robot file (default: the report's arm)")
    ap.add_argument(
        "--generated",
        metavar="DIR",
        help="folder the robot was generated into (default: generated/, "
        "or build/robots/<name>/ for another --robot, generated there first)",
    )
    ap.add_argument("--scenario", metavar="S", help="the recorded run (default: Task 10's wall run)")
    ap.add_argument("--build", metavar="B", help="build folder (default: build/firmware)")
    ap.add_argument("--max-steps", type=int, help="recorded controller steps (default 401)")
    ap.add_argument("--print", action="store_true", help="print the make command, run nothing")
    args = ap.parse_args(argv)
    if args.generated and not args.robot:
        print("error: --generated: give the robot file too (--robot FILE)", file=sys.stderr)
        return 2
    if CHECKOUT is None:
        print(
            "error: firmware: the build uses the make rules of a source checkout (mk/firmware.mk), which an "
            "installed armgen does not hold; run it from a clone of the repository",
            file=sys.stderr,
        )
        return 2
    cmd = make_command(args)
    if args.print:
        print(" ".join(cmd))
        return 0
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
