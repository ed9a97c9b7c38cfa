"""python -m firmware [--robot FILE] [--generated DIR] [--scenario S] [--build B] [--max-steps N]:
the generated controller of a robot built for a Cortex-M4F, run under QEMU on a recorded closed loop
and compared with the host's double precision (the `make firmware` check).

Without options, in a checkout: `make firmware` (the report's arm from generated/, Task 10's wall run,
build/firmware/). Otherwise the rules of firmware/build.mk run directly: the robot from DIR (default:
where the simulator finds or generates it, sim/api.py), the scenario S (a run with the momentum
observer, K_I; default: Task 10's wall run, for the report's arm), built into B (default:
<build root>/firmware/<robot>, see armgen/paths.py); nothing outside B and the caches is written.
A spatial arm (URDF) is the scenario's own `robot: {urdf: ..., tip: ..., lock: [...]}`: give
--scenario (and --generated) without --robot; DIR may hold a subset of its functions
(python -m derive --functions ..., firmware/README.md "Spatial arms").
Needs make, the ARM toolchain and QEMU (.ci/apt-packages.txt).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from armgen.cli import SCHEMA_HINT
from armgen.output import OutputError, OutputFolder
from armgen.paths import CHECKOUT, build_root, resource

FIRMWARE_SOURCES = Path(__file__).resolve().parent
DEFAULT_SCENARIO = "firmware/scenarios/task10_wall_complete_control.yaml"
BUILD_OWNER = "firmware-build"  # the manifest that marks a build folder as this command's
# What the simulator calls to record the run (sim/csrc/sim_loop.c: the plant's forward dynamics, the pose,
# twist and manipulability columns; sim/gains.py: M for the sampled damping limit), besides the scenario's
# controller and the observer: a folder generated with python -m derive --functions must hold them.
SIMULATOR_FUNCTIONS = ("fk", "fk_jacobian", "tcp_velocity", "manipulability", "mass_matrix", "forward_dynamics")


def selection_problem(generated: Path, robot: str) -> str | None:
    """Why a folder generated with --functions cannot record a run (None: it can, or it holds every function)."""
    path = generated / "api" / f"{robot}.json"
    try:
        api = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # the recorder names a missing or broken manifest itself
    if not api.get("selection"):
        return None
    have = {fn["name"] for fn in api.get("functions", [])}
    missing = [name for name in SIMULATOR_FUNCTIONS if name not in have]
    if not missing:
        return None
    return (
        f"{path}: generated with --functions without {', '.join(missing)}, which the simulator calls to record "
        f"the run; add {'them' if len(missing) > 1 else 'it'} to python -m derive --functions"
    )


def build_folder_problem(build: Path) -> str | None:
    """Why build may not hold the firmware's build products (None: it may): absent, empty, inside armgen's
    build folder, or an earlier firmware build (its manifest .armgen/firmware-build.json, written before make runs)."""
    if not build.exists():
        return None
    if not build.is_dir():
        return "is not a folder"
    inside = [build_root()] + ([CHECKOUT / "build"] if CHECKOUT is not None else [])
    if any(build.resolve().is_relative_to(root.resolve()) for root in inside):
        return None
    if not any(build.iterdir()) or (build / ".armgen" / f"{BUILD_OWNER}.json").is_file():
        return None
    return "holds files that are not a firmware build of armgen's (give an empty or new folder)"


def scenario_chain(scenario: Path):
    """The spatial chain a scenario's `robot: {urdf: ...}` mapping names, or None for a planar robot file
    (raises ValueError with the scenario's one-line error)."""
    from sim.scenario import ScenarioError
    from sim.scenario import scenario_chain as chain_of

    try:
        return chain_of(scenario)
    except ScenarioError as exc:
        raise ValueError(str(exc)) from None


def make_command(args) -> tuple[list[str], Path | None]:
    """The make invocation for these options and the build folder it writes (None: the checkout's
    `make firmware`, into build/firmware); raises ValueError with one line on bad input."""
    from derive.robot import RobotFileError, load_robot
    from sim.api import GeneratedCodeError, derive_flags, generated_folder

    if CHECKOUT is not None and not (args.robot or args.generated or args.scenario or args.build):
        cmd = ["make", "-C", str(CHECKOUT), "--no-print-directory", "firmware"]
        return cmd + ([f"FW_MAX_STEPS={args.max_steps}"] if args.max_steps is not None else []), None
    scenario = Path(args.scenario) if args.scenario else resource(DEFAULT_SCENARIO)
    if args.robot and Path(args.robot).suffix.lower() == ".urdf":
        raise ValueError(
            f"{args.robot}: --robot: a URDF arm is the scenario's robot mapping (urdf, tip, lock): give "
            "--scenario without --robot"
        )
    chain = None if args.robot else scenario_chain(scenario)
    robot_file = Path(chain.source) if chain is not None else Path(args.robot or resource("robots/planar3.yaml"))
    try:
        robot = chain if chain is not None else load_robot(robot_file)
        generated = Path(args.generated) if args.generated else generated_folder(robot)
    except (RobotFileError, GeneratedCodeError) as exc:
        raise ValueError(str(exc)) from None
    if problem := selection_problem(generated, robot.name):
        raise ValueError(problem)
    build = Path(args.build) if args.build else build_root() / "firmware" / robot.name
    if problem := build_folder_problem(build):  # the make rules write fixed names into it: refuse before any work
        raise ValueError(f"{build}: --build: {problem}")
    cmd = [
        "make",
        "-f",
        str(FIRMWARE_SOURCES / "build.mk"),
        "--no-print-directory",
        "firmware",
        f"FW_SRC={FIRMWARE_SOURCES}",
        f"PY={sys.executable}",
        f"FW_ROBOT={robot.name}",
        f"FW_ROBOT_FILE={robot_file.resolve()}",
        f"FW_GEN_DIR={generated.resolve() / 'c'}",
        f"FW_BUILD={build.resolve()}",
        f"FW_SCENARIO={scenario.resolve()}",
    ]
    if chain is not None:  # the load_urdf arguments that chose the chain, for the check's re-derivation
        cmd.append(f"FW_ROBOT_FLAGS={' '.join(derive_flags(chain))}")
    return cmd + ([f"FW_MAX_STEPS={args.max_steps}"] if args.max_steps is not None else []), build


def main(argv=None, prog: str = "python -m firmware") -> int:
    ap = argparse.ArgumentParser(
        prog=prog, description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--robot",
        metavar="FILE",
        help="planar robot file (default: the scenario's spatial arm if it names a URDF, else the report's arm)",
    )
    ap.add_argument(
        "--generated",
        metavar="DIR",
        help="folder the robot was generated into (python -m derive "
        "--robot FILE --out DIR; default: where the simulator finds or generates it)",
    )
    ap.add_argument("--scenario", metavar="S", help="the recorded run (default: Task 10's wall run)")
    ap.add_argument("--build", metavar="B", help="build folder")
    ap.add_argument("--max-steps", type=int, help="recorded controller steps (default 401)")
    ap.add_argument("--print", action="store_true", help="print the make command, run nothing")
    args = ap.parse_args(argv)
    try:
        cmd, build = make_command(args)
        if build is not None and not args.print:  # mark the folder as this command's before make writes into it
            folder = OutputFolder(build, BUILD_OWNER, tool="python -m firmware", shared=True, option="--build")
            with folder.transaction() as tx:
                tx.write_text("make-command.txt", " ".join(cmd) + "\n")
    except (ValueError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.print:
        print(" ".join(cmd))
        return 0
    return subprocess.run(cmd).returncode


if __name__ == "__main__":
    sys.exit(main())
