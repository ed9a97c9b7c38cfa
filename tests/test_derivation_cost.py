"""The derivation's cost is said before it starts (derive/cost.py).

`python -m derive` estimates its wall time from the link count: over a minute
it prints one warning line and runs; over ten minutes it refuses in one line
(exit 2, nothing derived or written) unless --allow-slow. The estimate's
constants reproduce the measured table of docs/derivation_cost.md.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

import derive.__main__ as derive_cli
from derive.cost import REFUSE_SECONDS, WARN_SECONDS, estimate_seconds

ROOT = Path(__file__).resolve().parents[1]


def planar_robot(folder: Path, links: int) -> Path:
    path = folder / f"planar{links}.yaml"
    rows = "".join("  - {length: 0.3, mass: 1.5, com: 0.12, inertia: 0.01, damping: 0.5}\n" for _ in range(links))
    path.write_text(f"name: arm{links}\ngravity: 9.81\nlinks:\n{rows}", encoding="utf-8")
    return path


@pytest.fixture
def no_work(monkeypatch):
    """derive_model and generate replaced: a test fails at once, instead of running for hours, if they start."""

    def started(*args, **kwargs):
        raise AssertionError("the derivation started")

    monkeypatch.setattr(derive_cli, "derive_model", started)
    monkeypatch.setattr("derive.codegen.generate.generate", started)


@pytest.fixture
def recorded_derivation(monkeypatch):
    """derive_model replaced by a recorder: the CLI's decision to run it is seen without the cost."""
    calls = []
    monkeypatch.setattr(derive_cli, "derive_model", lambda n, log=None: calls.append(n))
    return calls


def test_estimate_grows_with_every_link_and_generation_costs_more():
    for generate in (False, True):
        times = [estimate_seconds(n, generate) for n in range(2, 41)]
        assert all(b > a for a, b in zip(times, times[1:])), f"not increasing (generate={generate}): {times}"
    assert all(estimate_seconds(n, True) > estimate_seconds(n, False) for n in range(2, 41))
    assert estimate_seconds(10_000) < float("inf"), "the estimate overflows for a huge robot"


def test_estimate_reproduces_the_measured_table_of_the_docs():
    """Every measured row of docs/derivation_cost.md within the fit's stated accuracy
    (3 % derivation only, 15 % with generation): constants and table cannot drift apart."""
    text = (ROOT / "docs" / "derivation_cost.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| (\d+) \| ([\d.]+) \| ([\d.]+) \|", text, flags=re.MULTILINE)
    assert [int(n) for n, _, _ in rows] == [2, 3, 4, 5, 6], f"measured rows: {rows}"
    for n, derive_s, generate_s in rows:
        for generate, measured, tolerance in ((False, float(derive_s), 0.03), (True, float(generate_s), 0.15)):
            estimate = estimate_seconds(int(n), generate)
            assert abs(estimate / measured - 1) < tolerance, (
                f"{n} links, generate={generate}: estimate {estimate:.2f} s vs measured {measured} s"
            )


def test_twelve_links_are_refused_in_one_line_before_any_work(tmp_path):
    """The real CLI, with --out: exit 2 within 2 s, one line naming the file and the field,
    the output folder never created. Without the guard it would derive for days (killed at 20 s)."""
    robot, out = planar_robot(tmp_path, 12), tmp_path / "out"
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "derive", "--robot", str(robot), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=20,
    )
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert elapsed < 2.0, f"refusal took {elapsed:.2f} s"
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {robot}: links: 12 links: "), proc.stderr
    assert "estimated" in lines[0] and "--allow-slow" in lines[0], lines[0]
    assert proc.stdout == "" and not out.exists(), f"stdout {proc.stdout!r}; {out} exists: {out.exists()}"


def test_refusal_also_without_out(tmp_path, capsys, no_work):
    assert derive_cli.main(["--robot", str(planar_robot(tmp_path, 12))]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "derivation estimated" in err[0] and "--allow-slow" in err[0], err


def test_allow_slow_runs_it_after_one_warning_line(tmp_path, capsys, recorded_derivation):
    assert derive_cli.main(["--robot", str(planar_robot(tmp_path, 12)), "--allow-slow"]) == 0
    assert recorded_derivation == [12], "--allow-slow did not run the derivation"
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("warning: ") and "estimated" in err[0], err


@pytest.mark.parametrize("links", [3, 8])
def test_a_warning_line_only_over_a_minute(tmp_path, capsys, recorded_derivation, links):
    """3 links (1 s): silent; 8 links derivation only (~2 min): one warning line, then it runs."""
    estimate = estimate_seconds(links, generate=False)
    assert (estimate > WARN_SECONDS) == (links == 8) and estimate < REFUSE_SECONDS, estimate
    assert derive_cli.main(["--robot", str(planar_robot(tmp_path, links))]) == 0
    assert recorded_derivation == [links]
    err = capsys.readouterr().err.splitlines()
    if links == 8:
        assert len(err) == 1 and err[0].startswith(f"warning: {tmp_path}") and "estimated" in err[0], err
    else:
        assert err == [], err
