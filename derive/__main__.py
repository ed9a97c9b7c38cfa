"""python -m derive [--robot FILE] [--out DIR] [--functions F,G,...] [--force]: validate a robot file,
derive its model and generate C, numpy and CasADi code into DIR, in one
transaction that replaces or removes only the files of this robot's manifest
(DIR/.armgen/derive-<name>.json; see armgen/output.py): a failed run leaves DIR
as it was. DIR is checked before the derivation starts. Defaults regenerate the
report's arm into generated/. With --robot and no --out it only validates and
derives (printing the stage times), so trying another robot file never
overwrites the checked-in code. --functions emits only the named functions
(e.g. for firmware that embeds one controller): every target (C, numpy, CasADi,
bindings, manifest) reads the same reduced spec, and the lowering does only
their work."""

from __future__ import annotations

import argparse
import sys
import time

from armgen.cli import SCHEMA_HINT
from armgen.output import OutputError, OutputFolder
from armgen.paths import CHECKOUT, resource
from armgen.yaml_input import InputFileError

from .cost import admit
from .model import derive_model
from .robot import Robot, load_robot
from .spatial.chain import Chain
from .spatial.derivation import derive_spatial

# The report's arm, and (in a checkout) the repository's generated/; never relative to the cwd.
DEFAULT_ROBOT = resource("robots/planar3.yaml")
DEFAULT_OUT = CHECKOUT / "generated" if CHECKOUT is not None else None


def main(argv=None, prog: str = "python -m derive") -> int:
    ap = argparse.ArgumentParser(prog=prog, description=__doc__, epilog=SCHEMA_HINT)
    ap.add_argument(
        "--robot",
        default=None,
        help="robot file: a planar arm's YAML, or a URDF (*.urdf) for a spatial serial chain "
        "(default: the report's arm, robots/planar3.yaml)",
    )
    urdf = ap.add_argument_group("URDF chains (docs/urdf_input.md)")
    urdf.add_argument("--base", default=None, help="base link (default: the tree's root)")
    urdf.add_argument("--tip", default=None, help="tip link (default: the single leaf below the base)")
    urdf.add_argument(
        "--lock",
        default="",
        help="comma-separated joints off the chain to hold at 0 and merge (e.g. a gripper's fingers)",
    )
    urdf.add_argument("--gravity", default=None, help="gravity along -z of the base frame (m/s^2; default 9.81)")
    urdf.add_argument("--name", default=None, help="C prefix and module name (default: the URDF robot name)")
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
        "--functions",
        default=None,
        metavar="F,G,...",
        help="emit only these functions (comma-separated spec names, e.g. "
        "fk,mass_matrix,gravity_torque,cartesian_impedance,observer_step); each one's _sc and batch entries "
        'follow it, and what its emission needs is added and listed in the manifest\'s "selection": a '
        "controller's task function (complete_control's cartesian_impedance) and both observer functions "
        "(observer_init with observer_step). An unknown name is refused (exit 2, nothing written) with the "
        "valid names. Default: every function",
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
    spatial = args.robot.lower().endswith(".urdf")
    robot: Robot | Chain
    try:
        if spatial:
            from .urdf import load_urdf

            robot = load_urdf(
                args.robot,
                base=args.base,
                tip=args.tip,
                lock=tuple(x.strip() for x in args.lock.split(",") if x.strip()),
                gravity=args.gravity,
                name=args.name,
            )
        else:
            for flag in ("base", "tip", "gravity", "name"):
                if getattr(args, flag) is not None:
                    ap.error(f"--{flag} applies to URDF files only")
            if args.lock:
                ap.error("--lock applies to URDF files only")
            robot = load_robot(args.robot)
    except InputFileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not spatial and not admit(robot, generate=args.out is not None, allow_slow=args.allow_slow):
        return 2
    folder: OutputFolder | None = None
    if args.out is not None:
        from .codegen.generate import output_folder

        try:
            folder = output_folder(robot, args.out, args.force)  # before the derivation: it takes seconds
        except OutputError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    what = "joints" if spatial else "links"
    print(f"robot {robot.name}: {robot.dof} {what} from {robot.source}")
    log = lambda name, dt: print(f"  {name:<16s}{dt * 1e3:9.1f} ms", flush=True)  # noqa: E731
    selected = None if args.functions is None else args.functions.split(",")
    t0 = time.perf_counter()
    if args.out is None and selected is None:
        if isinstance(robot, Chain):
            derive_spatial(robot, log=log)
        else:
            derive_model(robot.dof, log=log)
        print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
        print("derived only; pass --out DIR to generate code")
        return 0
    from .codegen.generate import build_module, emit
    from .codegen.spec import SelectionError

    try:
        module = build_module(robot, log=log, functions=selected)
    except SelectionError as exc:
        print(f"error: --functions: {exc}", file=sys.stderr)
        return 2
    if module.selection is not None:
        added = "".join(f"; added {name}: {why}" for name, why in module.selection.added)
        print(f"  functions: {', '.join(fn.name for fn in module.functions)}{added}")
    if folder is None:
        print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
        print("derived only; pass --out DIR to generate code")
        return 0
    try:
        emit(module, folder, log=log)
    except OutputError as exc:  # e.g. a file of another robot where ours would go
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"  {'total':<16s}{(time.perf_counter() - t0) * 1e3:9.1f} ms")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
