"""The requirements of make bench's own venv (build/bench/venv): pyproject.toml's bench extra minus what
requirements.lock already pins (those are in .venv), after checking that every pin the two share agrees.

    python3 benchmarks/bench_env.py OUT     writes OUT (one requirement a line), or exits 1 naming a disagreement

Installed with `pip install -r OUT -c requirements.lock`, so SymForce's own dependencies (sympy, numpy, ...)
come at the lock's versions. Standard library only (it runs before any venv exists).
"""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _name(requirement: str) -> str:
    return re.split(r"[=<>!~\[; ]", requirement, maxsplit=1)[0].strip().lower().replace("_", "-")


def main(argv: list[str]) -> int:
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]
    bench = extra["bench"]
    lock = {}
    for line in (ROOT / "requirements.lock").read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            lock[_name(line)] = line
    own, bad = [], []
    for req in bench:
        if "==" not in req:
            bad.append(f"{req}: not an exact pin")
        elif _name(req) in lock:
            if lock[_name(req)].replace(" ", "").lower() != req.replace(" ", "").lower():
                bad.append(f"{req}: requirements.lock pins {lock[_name(req)]}")
        else:
            own.append(req)
    if bad:
        print(f"pyproject.toml: bench extra: {'; '.join(bad)}", file=sys.stderr)
        return 1
    Path(argv[1]).write_text("".join(f"{r}\n" for r in own), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
