"""python -m sim run SCENARIO.yaml --out DIR | python -m sim report --out DIR

run     simulate one scenario; write DIR/trajectory.csv and DIR/figure.png
report  simulate every scenario in sim/scenarios; write per-run folders,
        DIR/summary.json and DIR/index.html
Errors are one line on stderr (exit status 2); nothing is written then.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .native import SimulationError
from .scenario import ScenarioError


def _run(args) -> int:
    from .files import atomic_path
    from .plots import save_figure
    from .run import simulate
    from .scenario import load_scenario
    from .trajectory import write_csv

    scenario = load_scenario(args.scenario)
    result = simulate(scenario)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kept = result.trajectory.every(scenario.output_every)
    # Both files are staged and renamed only once both are written.
    with atomic_path(out / "trajectory.csv") as csv_tmp, atomic_path(out / "figure.png") as png_tmp:
        write_csv(kept, csv_tmp)
        save_figure(scenario, result.gains, kept, png_tmp)
    print(f"{scenario.name}: {scenario.n_steps} steps in {result.wall_seconds * 1e3:.1f} ms; "
          f"wrote {out / 'trajectory.csv'} ({kept.t.size} rows), {out / 'figure.png'}")
    return 0


def _report(args) -> int:
    from .report import make_report
    make_report(Path(args.out), workers=args.jobs)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="simulate one scenario")
    p_run.add_argument("scenario", help="scenario file (YAML)")
    p_run.add_argument("--out", required=True, help="output directory")
    p_run.set_defaults(func=_run)
    p_rep = sub.add_parser("report", help="simulate every scenario and write the report")
    p_rep.add_argument("--out", default="report", help="output directory (default: report)")
    p_rep.add_argument("--jobs", type=int, default=2, help="processes writing figures (default 2)")
    p_rep.set_defaults(func=_report)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, SimulationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:                   # e.g. an output path that is a file or not writable
        print(f"error: {exc.filename or args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
