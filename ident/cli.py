"""python -m ident fit | excite | simulate (armgen ident ...): identification from logs.

fit       base parameters from a log, their standard errors and condition number, a
          physically consistent robot file and a validation figure, into --out DIR:
          DIR/fit.json, DIR/<name>.yaml, DIR/validation.png
excite    design an excitation trajectory (ident/excitation.py) into DIR/excitation.yaml
simulate  run a plant robot along an excitation under computed torque (ident/tracking.py)
          and write the log DIR/log.csv ('# robot: NAME', then sim's trajectory.csv columns)

DIR is checked before any work and written in one transaction that replaces or removes
only what this command wrote there before (DIR/.armgen/ident-<command>.json; see
armgen/output.py); --force writes into a folder holding other files, never replacing them.
Errors are one line on stderr (exit status 2); nothing is written then. The formats:
docs/identification.md, docs/file_formats.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from armgen.output import OutputError, OutputFolder
from armgen.yaml_input import InputFileError

FORCE_HELP = (
    "write into a folder holding other files, or a protected one (the repository, the current or "
    "home directory); files this command did not write are still never replaced or removed"
)
HOLDOUT = 0.2  # the log's tail held out for validation when no --validate log is given


class UsageError(ValueError):
    """A bad option value; one line OPTION: PROBLEM."""


def _floats(text: str | None, what: str):
    if text is None:
        return None
    try:
        return [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"{what}: expected numbers separated by commas, got {text!r}") from None


def _settings(args):
    from .fit import PATHS, Settings

    if args.path not in PATHS:
        raise UsageError(f"--path: expected one of {', '.join(PATHS)}, got {args.path!r}")
    cutoff = None if args.cutoff in (None, 0) else float(args.cutoff)
    if args.decimate is not None and args.decimate < 1:
        raise UsageError(f"--decimate: must be >= 1, got {args.decimate}")
    if not 0 < args.window <= 10:
        raise UsageError(f"--window: must lie in (0, 10] s, got {args.window}")
    if args.min_speed < 0:
        raise UsageError(f"--min-speed: must be >= 0, got {args.min_speed}")
    if args.average < 1:
        raise UsageError(f"--average: must be >= 1, got {args.average}")
    if not args.fusion >= 0:
        raise UsageError(f"--fusion: must be >= 0 s, got {args.fusion}")
    return Settings(
        path=args.path,
        cutoff=cutoff,
        decimate=args.decimate,
        window=args.window,
        min_speed=args.min_speed,
        average=args.average,
        fusion=args.fusion,
    )


def fit_json(robot, log, settings, info, solution, rows, validation, phys, yaml_name, timing) -> dict:
    def num(x):
        return float(x) if np.isfinite(x) else None

    return {
        "format": 1,
        "robot": robot.name,
        "robot_file": Path(robot.source).name,
        "log": Path(log.path).name,
        "log_robot": log.robot,
        "columns": log.columns,
        "signals": rows.sources,
        "path": settings.path,
        "settings": {
            "cutoff_hz": settings.cutoff,
            "decimate": settings.step(1.0 / log.dt),
            "window_s": settings.window if settings.path == "momentum" else None,
            "min_speed_rad_s": settings.min_speed,
            "average_steps": settings.average if settings.path == "torque" else None,
            "fusion_window_s": settings.fusion,
            "sample_time_s": log.dt,
            "log_rows_fitted": int(log.rows),
            "left_out_slow_fraction": round(rows.dropped, 6),
        },
        "equations": int(solution.rows),
        "base_parameters": [
            {
                "name": name,
                "unit": unit,
                "value": float(v),
                "std_error": float(s),
                "rel_std_error_pct": num(r),
            }
            for name, unit, v, s, r in zip(
                info.base_names, info.base_units, solution.theta_b, solution.std, solution.rel_std_pct
            )
        ],
        "condition_number": solution.condition,
        "rms_residual": solution.rms,
        "rms_residual_joint": [float(x) for x in solution.rms_joint],
        "residual_sigma": solution.sigma,
        "validation": {
            "source": validation.source,
            "rms_pct": validation.rms_pct,
            "rms_pct_joint": [float(x) for x in validation.rms_pct_joint],
            "samples": int(validation.t.size),
            "figure": "validation.png",
        },
        "physical": {
            "robot_file": yaml_name,
            "theta": {name: float(v) for name, v in zip(info.names, phys.theta)},
            "coulomb": [float(x) for x in phys.coulomb],
            "offset": [float(x) for x in phys.offset],
            "base_mismatch": phys.base_mismatch,
            "distance_to_prior": phys.distance,
        },
        "timing_s": timing,
    }


def _fit(args) -> int:
    from armgen.yaml_input import load_yaml
    from derive.robot import RobotFileError, load_robot, parse_robot
    from sim.model import GeneratedModel

    from . import fit as F
    from .log import read_log
    from .physical import physical, robot_yaml
    from .plots import save_validation

    began = time.perf_counter()
    robot = load_robot(args.robot)
    settings = _settings(args)
    if not 0 < args.holdout < 1:
        raise UsageError(f"--holdout: must lie in (0, 1), got {args.holdout}")
    name = args.name or robot.name
    folder = OutputFolder(args.out, "ident-fit", tool="python -m ident fit", force=args.force)
    log = read_log(args.log, robot, q=args.q, dq=args.dq)
    if args.validate:
        val_log = read_log(args.validate, robot, q=args.q, dq=args.dq)
        fit_log, source = log, f"the log {Path(args.validate).name}"
    else:
        cut = int(round(log.rows * (1 - args.holdout)))
        fit_log, val_log = log.part(0, cut), log.part(cut, log.rows)
        source = f"the last {100 * args.holdout:g} % of {Path(args.log).name}, held out of the fit"
    model = GeneratedModel(robot, args.generated)
    info = F.identification(model)
    t0 = time.perf_counter()
    solution, rows = F.fit(model, fit_log, settings, info.base_names)
    validation = F.validate(model, val_log, solution.theta_b, settings, source)
    phys = physical(info, solution.theta_b, robot, where=args.log)
    yaml_name = f"{name}.yaml"
    note = [
        f"Identified by `python -m ident fit` from {Path(args.log).name} ({settings.path} path) with the",
        f"lengths and gravity of {Path(robot.source).name}. No robot-file field holds these (fit.json has them):",
        "Coulomb friction fc = [" + ", ".join(f"{x:.6g}" for x in phys.coulomb) + "] N m,",
        "torque offset fo = [" + ", ".join(f"{x:.6g}" for x in phys.offset) + "] N m.",
    ]
    text = robot_yaml(robot, phys.links, name, note)
    target = Path(args.out) / yaml_name
    try:
        parse_robot(_load_text(text, target, load_yaml), target)
    except RobotFileError as exc:
        raise F.FitError(target, "physical", f"the robot file written from the fit would be refused: {exc}") from None
    timing = {"fit": round(time.perf_counter() - t0, 3)}
    doc = fit_json(robot, fit_log, settings, info, solution, rows, validation, phys, yaml_name, timing)
    with folder.transaction() as tx:
        tx.write_text("fit.json", json.dumps({k: v for k, v in doc.items() if k != "timing_s"}, indent=1) + "\n")
        tx.write_text(yaml_name, text)
        save_validation(validation, tx.path("validation.png"), f"{robot.name}, {settings.path} path")
    worst = max(
        info.base_names, key=lambda b: doc["base_parameters"][info.base_names.index(b)]["rel_std_error_pct"] or 0
    )
    print(
        f"{robot.name}: {info.nb} base parameters from {solution.rows} equations ({settings.path} path), "
        f"condition number {solution.condition:.4g}, rms residual {solution.rms:.4g} N m, largest relative "
        f"standard error {worst}; validation rms error {validation.rms_pct:.3g} %; wrote "
        f"{Path(args.out) / 'fit.json'}, {target}, {Path(args.out) / 'validation.png'} "
        f"({time.perf_counter() - began:.1f} s)"
    )
    return 0


def _load_text(text: str, target: Path, load_yaml):
    """The YAML document of text through the project's loader (it reads files: a temporary one)."""
    import tempfile

    from derive.robot import RobotFileError

    with tempfile.TemporaryDirectory(prefix="ident-") as tmp:
        p = Path(tmp) / target.name
        p.write_text(text, encoding="utf-8")
        return load_yaml(p, RobotFileError)


def _excite(args) -> int:
    from derive.robot import load_robot

    from . import excitation

    robot = load_robot(args.robot)
    folder = OutputFolder(args.out, "ident-excite", tool="python -m ident excite", force=args.force)
    ex = excitation.design(
        robot,
        harmonics=args.harmonics,
        base_frequency=2 * np.pi / args.period,
        seed=args.seed,
        criterion=args.criterion,
        generated=args.generated,
    )
    with folder.transaction() as tx:
        ex.save(tx.path("excitation.yaml"))
    print(
        f"{robot.name}: {ex.harmonics} harmonics, period {ex.period:g} s, condition number "
        f"{ex.condition_number:.4g} (scaled {ex.scaled_condition_number:.4g}); wrote {Path(args.out) / 'excitation.yaml'}"
    )
    return 0


def _simulate(args) -> int:
    from derive.robot import load_robot
    from sim.scenario import load_scenario

    from . import tracking
    from .excitation import Excitation
    from .log import write_log

    plant = load_robot(args.plant)
    nominal = load_robot(args.nominal) if args.nominal else plant
    ex = Excitation.load(args.excitation)
    noise = load_scenario(args.noise_from).noise if args.noise_from else None
    folder = OutputFolder(args.out, "ident-simulate", tool="python -m ident simulate", force=args.force)
    tr = tracking.track(
        plant,
        ex,
        nominal=nominal,
        duration=args.duration,
        dt=args.dt,
        coulomb=_floats(args.coulomb, "--coulomb"),
        offset=_floats(args.offset, "--offset"),
        noise=noise,
    )
    with folder.transaction() as tx:
        write_log(tr, tx.path("log.csv"), plant.name)
    print(f"{plant.name}: {tr.t.size} rows over {tr.t[-1]:g} s; wrote {Path(args.out) / 'log.csv'}")
    return 0


def main(argv=None, prog: str = "python -m ident") -> int:
    from armgen.cli import SCHEMA_HINT

    from .fit import AVERAGE, MIN_SPEED, WINDOW
    from .signals import FUSION_WINDOW

    ap = argparse.ArgumentParser(
        prog=prog, description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("fit", help="identify the base parameters and a robot file from a log", epilog=SCHEMA_HINT)
    p.add_argument("--robot", required=True, help="robot file (its lengths and gravity; the prior of the fit)")
    p.add_argument("--log", required=True, help="log CSV: t, q1.., tau1.. (dq1.. optional); docs/file_formats.md")
    p.add_argument("--out", required=True, help="output folder: fit.json, <name>.yaml, validation.png")
    p.add_argument("--validate", help=f"a second log to validate on (default: the last {HOLDOUT:g} of --log)")
    p.add_argument("--holdout", type=float, default=HOLDOUT, help=f"tail fraction held out (default {HOLDOUT:g})")
    p.add_argument("--path", default="torque", help="torque (default) or momentum (q- and dq-only)")
    p.add_argument("--q", default="auto", help="angle columns: auto (q_meas if present, else q), or a prefix")
    p.add_argument("--dq", default="auto", help="velocity columns: auto (those of the angles), none, or a prefix")
    p.add_argument("--cutoff", type=float, help="Hz: zero-phase low-pass on rows and tau (default none)")
    p.add_argument("--decimate", type=int, help="keep every k-th row (default 1; fs/(2 cutoff) with --cutoff)")
    p.add_argument("--window", type=float, default=WINDOW, help=f"momentum path window, s (default {WINDOW:g})")
    p.add_argument(
        "--average",
        type=int,
        default=AVERAGE,
        help=f"torque path: boxcar over this many held steps, rows and tau alike (default {AVERAGE}; 1: none)",
    )
    p.add_argument(
        "--fusion",
        type=float,
        default=FUSION_WINDOW,
        help=f"s: fuse the angles with the logged velocities over this window (default {FUSION_WINDOW:g}; 0: off)",
    )
    p.add_argument(
        "--min-speed", type=float, default=MIN_SPEED, help=f"leave out samples slower, rad/s (default {MIN_SPEED:g})"
    )
    p.add_argument("--name", help="name of the written robot (default: the input robot's)")
    p.add_argument("--generated", metavar="GEN", help="folder of the robot's generated code (default: found)")
    p.add_argument("--force", action="store_true", help=FORCE_HELP)
    p.set_defaults(func=_fit)
    e = sub.add_parser("excite", help="design an excitation trajectory", epilog=SCHEMA_HINT)
    e.add_argument("--robot", required=True)
    e.add_argument("--out", required=True, help="output folder: excitation.yaml")
    e.add_argument("--harmonics", type=int, default=5)
    e.add_argument("--period", type=float, default=10.0, help="s (default 10)")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument(
        "--criterion", default="scaled", help="scaled (default: columns normalised) or cond (the raw regressor)"
    )
    e.add_argument("--generated", metavar="GEN")
    e.add_argument("--force", action="store_true", help=FORCE_HELP)
    e.set_defaults(func=_excite)
    s = sub.add_parser("simulate", help="simulate a plant along an excitation; write its log", epilog=SCHEMA_HINT)
    s.add_argument("--plant", required=True, help="the plant's robot file")
    s.add_argument("--nominal", help="the controller's robot file (default: the plant)")
    s.add_argument("--excitation", required=True, help="excitation.yaml (python -m ident excite)")
    s.add_argument("--out", required=True, help="output folder: log.csv")
    s.add_argument("--duration", type=float, help="s (default two periods)")
    s.add_argument("--dt", type=float, default=1e-3)
    s.add_argument("--coulomb", help="plant Coulomb friction per joint, N m (comma-separated)")
    s.add_argument("--offset", help="plant torque offset per joint, N m (comma-separated)")
    s.add_argument("--noise-from", metavar="SCENARIO", help="measurement noise: this scenario's noise block")
    s.add_argument("--force", action="store_true", help=FORCE_HELP)
    s.set_defaults(func=_simulate)
    args = ap.parse_args(argv)
    from sim.api import GeneratedCodeError

    from .excitation import DesignError
    from .tracking import TrackingError

    try:
        return args.func(args)
    except (InputFileError, OutputError, GeneratedCodeError, UsageError, DesignError, TrackingError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: {exc.filename or getattr(args, 'out', '')}: {exc.strerror or exc}", file=sys.stderr)
        return 2
