"""Wall time of the whole `python -m sim report` (every scenario, figures,
CSVs, summary.json, index.html), as `make` runs it.

    .venv/bin/python benchmarks/sim/bench_report.py [--repeats R]

Each repeat is a fresh process writing to a temporary directory. Prints the
median and the machine's load average (the machine is shared), and the
report's own split into simulation and output time; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    walls, splits = [], []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "report"
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "sim", "report", "--out", str(out)],
                cwd=ROOT,
                check=True,
                stdout=subprocess.DEVNULL,
                env={**os.environ, "PYTHONPATH": str(ROOT)},
            )
            walls.append(time.perf_counter() - t0)
            splits.append(json.loads((out / "summary.json").read_text())["timing_s"])
    load = os.getloadavg()
    print(
        f"python -m sim report: median {statistics.median(walls):.2f} s wall over {args.repeats} runs "
        f"(min {min(walls):.2f} s, max {max(walls):.2f} s; target < 10 s)"
    )
    print(
        f"  inside the run: simulate {statistics.median(s['simulate'] for s in splits):.2f} s, "
        f"outputs (verdicts, CSVs, figures) {statistics.median(s['outputs'] for s in splits):.2f} s; "
        "the rest is interpreter start and imports"
    )
    print(f"  load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
