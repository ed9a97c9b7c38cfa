"""Per-stage time of the symbolic derivation for 3-, 4- and 5-link arms.

    .venv/bin/python benchmarks/derive_benchmark.py [--links 3 4 5] [--repeats 3]

Each run derives in a fresh interpreter (SymPy's global cache would otherwise
make every run after the first look faster than a real `python -m derive`),
and the table shows the median over the repeats, in milliseconds, with each
total's ratio to the 3-link total. A benchmark, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _child(n: int) -> None:
    sys.path.insert(0, str(ROOT))
    from derive import derive_model

    t0 = time.perf_counter()
    model = derive_model(n)
    total = time.perf_counter() - t0
    print(json.dumps({"stages": model.timings, "total": total}))


def _run(n: int) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--child", str(n)],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--links", type=int, nargs="+", default=[3, 4, 5])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child is not None:
        _child(args.child)
        return 0

    medians: dict[int, dict[str, float]] = {}
    stage_names: list[str] = []
    for n in args.links:
        runs = [_run(n) for _ in range(args.repeats)]
        names = [name for name, _ in runs[0]["stages"]]
        stage_names = stage_names or names
        medians[n] = {name: statistics.median(dict(r["stages"])[name] for r in runs) for name in names}
        medians[n]["total"] = statistics.median(r["total"] for r in runs)

    width = 12
    print(
        f"derive_model(n), median of {args.repeats} fresh runs, ms "
        f"({os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f})"
    )
    print(f"{'stage':<16s}" + "".join(f"{f'n = {n}':>{width}s}" for n in args.links))
    for name in stage_names + ["total"]:
        print(f"{name:<16s}" + "".join(f"{medians[n][name] * 1e3:>{width}.1f}" for n in args.links))
    base = medians[args.links[0]]["total"]
    print(
        f"{'ratio to n=' + str(args.links[0]):<16s}"
        + "".join(f"{medians[n]['total'] / base:>{width}.2f}" for n in args.links)
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
