"""sim/README.md's trajectory.csv table is the CSV a run writes: every column, in order, and what
its last cell claims about a run without an observer, noise or a wall.

Two 3 s runs of Task 11's setup (impedance into the wall, here tilted so that Fx and Fy both act): with observer,
noise and wall, and with all three removed. Each run is written with write_csv and read back, so
the table is checked against the file a user gets, not against the in-memory arrays.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import sim_helpers as sh

from sim.trajectory import read_csv, write_csv

README = sh.ROOT / "sim" / "README.md"
N = 3
SECTION = "## `trajectory.csv`"
ZERO = {"0 without an observer", "0 without a wall"}
SAME = {"= q without noise": "q", "= dq without noise": "dq"}


def documented() -> list[tuple[str, str]]:
    """(CSV column, last cell) per documented column, `name1`..`namen` expanded for n = 3."""
    text = README.read_text(encoding="utf-8")
    assert SECTION in text, f"{README}: no section {SECTION!r}"
    rows = [line for line in text.split(SECTION, 1)[1].split("\n## ", 1)[0].splitlines() if line.startswith("| `")]
    out = []
    for row in rows:
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", row)[1:-1]]
        for name in re.findall(r"`([^`]+)`", cells[0].split("..")[0]):
            if ".." in cells[0]:
                out.extend((f"{name[:-1]}{i}", cells[-1]) for i in range(1, N + 1))
            else:
                out.append((name, cells[-1]))
    return out


def _csv(result, path):
    write_csv(result.trajectory.every(10), path)
    return read_csv(path)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("csv")
    full = sh.run("task11_observer_noise", duration=3.0, wall={"normal": [0.96, 0.28]})  # tilted: Fy != 0
    bare = sh.run("task11_observer_noise", duration=3.0, observer=None, noise=None, wall=None)
    return _csv(full, folder / "full.csv"), _csv(bare, folder / "bare.csv")


def test_documented_columns_are_the_csv_header_in_order(runs):
    """Fails when a column is added, removed, renamed or moved in the CSV but not in sim/README.md."""
    full, _ = runs
    assert [name for name, _ in documented()] == list(full), (
        f"sim/README.md documents {[n for n, _ in documented()]}, the CSV holds {list(full)}"
    )


def test_columns_documented_as_zero_are_zero_only_without_their_source(runs):
    """A '0 without ...' column is all zero in the bare run and not in the full one; '= q without
    noise' equals q in the bare run and differs in the full one; every other column has a non-zero
    value in the bare run (so no zero column goes undocumented)."""
    full, bare = runs
    for name, claim in documented():
        if claim in ZERO:
            assert np.all(bare[name] == 0), f"{name}: documented '{claim}', max |value| {np.max(np.abs(bare[name]))}"
            assert np.any(full[name] != 0), f"{name}: all zero even with observer, noise and wall"
        elif claim in SAME:
            state = SAME[claim] + name[len(SAME[claim]) + len("_meas") :]
            assert np.array_equal(bare[name], bare[state]), f"{name}: documented '{claim}' but differs from {state}"
            assert not np.array_equal(full[name], full[state]), f"{name}: equals {state} even with noise"
        else:
            assert claim == "", f"{name}: unknown claim {claim!r} (the test knows {sorted(ZERO | set(SAME))})"
            assert np.any(bare[name][1:] != 0), f"{name}: all zero without observer, noise and wall, not documented"
