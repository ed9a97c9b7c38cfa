"""python -m sim run SCENARIO.yaml --out DIR | python -m sim report --out DIR

run     simulate one scenario; write DIR/trajectory.csv and DIR/figure.png
report  simulate every scenario in sim/scenarios; write per-run folders,
        DIR/summary.json and DIR/index.html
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

from .native import SimulationError
from .scenario import ScenarioError


FORCE_HELP = ("write into a folder holding other files, or a protected one (the repository, the current or "
              "home directory); files this command did not write are still never replaced or removed")


def _run(args) -> int:
    from .plots import save_figure
    from .run import simulate
    from .scenario import load_scenario
    from .trajectory import write_csv

    scenario = load_scenario(args.scenario)
    folder = OutputFolder(args.out, "sim-run", tool="python -m sim run", force=args.force)
    result = simulate(scenario)
    out = Path(args.out)
    kept = result.trajectory.every(scenario.output_every)
    with folder.transaction() as tx:          # both files, or neither
        write_csv(kept, tx.path("trajectory.csv"))
        save_figure(scenario, result.gains, kept, tx.path("figure.png"))
    print(f"{scenario.name}: {scenario.n_steps} steps in {result.wall_seconds * 1e3:.1f} ms; "
          f"wrote {out / 'trajectory.csv'} ({kept.t.size} rows), {out / 'figure.png'}")
    return 0


def _report(args) -> int:
    from .report import make_report
    make_report(args.out, workers=args.jobs, force=args.force)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="simulate one scenario")
    p_run.add_argument("scenario", help="scenario file (YAML)")
    p_run.add_argument("--out", required=True, help="output directory")
    p_run.add_argument("--force", action="store_true", help=FORCE_HELP)
    p_run.set_defaults(func=_run)
    p_rep = sub.add_parser("report", help="simulate every scenario and write the report")
    p_rep.add_argument("--out", default="report", help="output directory (default: report)")
    p_rep.add_argument("--jobs", type=int, default=2, help="processes writing figures (default 2)")
    p_rep.add_argument("--force", action="store_true", help=FORCE_HELP)
    p_rep.set_defaults(func=_report)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, SimulationError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:                   # e.g. an output path that is a file or not writable
        print(f"error: {exc.filename or args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
