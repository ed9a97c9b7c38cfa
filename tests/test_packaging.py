"""`pip install .` gives a working `armgen` command, independent of the repository and of the cwd.

The wheel is built from the repository's files (copied, so the build leaves
nothing in the checkout), installed into a fresh folder and run from an
unrelated directory with the repository nowhere on the path. Oracles: the
checked-in generated/ (the installed templates must print the same files,
byte for byte) and the repository's own docs (the schema the command prints).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _repo_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.decode()
    return [f for f in out.split("\0") if f and (ROOT / f).is_file()]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(site folder, console script, environment, an unrelated cwd) of a fresh install of the wheel."""
    tmp = tmp_path_factory.mktemp("pkg")
    src = tmp / "src"
    for rel in _repo_files():
        if rel.startswith(("generated/", "tests/", "benchmarks/")):
            continue  # not part of the package
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, src / rel)
    wheels = tmp / "wheels"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "--no-build-isolation",
            "--disable-pip-version-check",
            "-w",
            str(wheels),
            str(src),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = wheels.glob("armgen-*.whl")
    site = tmp / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--disable-pip-version-check",
            "--target",
            str(site),
            str(wheel),
        ],
        check=True,
        capture_output=True,
    )
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ARMGEN_BUILD")}
    env["PYTHONPATH"] = str(site)
    env["ARMGEN_BUILD"] = str(tmp / "cache")
    elsewhere = tmp / "elsewhere"
    elsewhere.mkdir()
    return site, site / "bin" / "armgen", env, elsewhere


def _armgen(installed, *args, check=True):
    site, script, env, cwd = installed
    return subprocess.run([str(script), *args], cwd=cwd, env=env, capture_output=True, text=True, check=check)


def test_the_installed_command_runs_the_installed_package(installed):
    """`armgen --version` answers, and the package it imports is the installed copy (not the checkout):
    a wheel missing a module, or a command importing from the repository, fails here."""
    site, _, env, cwd = installed
    assert _armgen(installed, "--version").stdout.strip().startswith("armgen ")
    where = subprocess.run(
        [
            sys.executable,
            "-c",
            "import armgen.paths as p, derive, sim, firmware; "
            "print(p.CHECKOUT, p.source_root(), derive.__file__, sim.__file__)",
        ],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert where[0] == "None"
    assert all(Path(w).resolve().is_relative_to(site.resolve()) for w in where[1:]), where


def test_every_help_points_to_the_schemas(installed):
    """Each subcommand's --help names `armgen schema robot` and `armgen schema scenario`."""
    for command in (["generate"], ["sim"], ["sim", "run"], ["sim", "report"], ["bindings"], ["firmware"]):
        text = " ".join(_armgen(installed, *command, "--help").stdout.split())  # unwrapped
        assert "armgen schema robot" in text and "armgen schema scenario" in text, command


def test_schema_prints_the_documented_file_formats(installed):
    """`armgen schema robot|scenario` print the sections of docs/file_formats.md, from the installed data."""
    doc = (ROOT / "docs" / "file_formats.md").read_text(encoding="utf-8")
    robot = _armgen(installed, "schema", "robot").stdout
    scenario = _armgen(installed, "schema", "scenario").stdout
    assert robot.startswith("Robot files\n") and "`com` is the distance" in robot and "`com` is the distance" in doc
    assert scenario.startswith("Scenario files\n") and "| `robot` |" in scenario
    assert "Scenario files" not in robot


def test_installed_generation_prints_the_checked_in_files(installed, tmp_path):
    """`armgen generate` from an unrelated directory, with the installed templates and robot file, writes
    exactly the files of generated/, byte for byte (a template missing from the wheel, or output that
    depends on the cwd or the install location, differs)."""
    out = tmp_path / "out"
    proc = _armgen(
        installed,
        "generate",
        "--robot",
        str(installed[0] / "armgen" / "data" / "robots" / "planar3.yaml"),
        "--out",
        str(out),
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    manifest = ".armgen/derive-arm3.json"
    assert (out / manifest).read_bytes() == (ROOT / "generated" / manifest).read_bytes()
    files = json.loads((out / manifest).read_text(encoding="utf-8"))["files"]
    differ = [rel for rel in files if (out / rel).read_bytes() != (ROOT / "generated" / rel).read_bytes()]
    assert differ == []


def test_installed_simulation_runs_a_bundled_scenario(installed, tmp_path):
    """`armgen sim run` of a scenario shipped with the package, from an unrelated directory: the robot is
    generated and its loop built into the build cache ($ARMGEN_BUILD), never beside the package, and the
    run's trajectory equals the checkout's run of the same scenario (a csrc file or scenario missing from
    the wheel, or a path resolved against the cwd, fails)."""
    site, _, env, _ = installed
    scenario = site / "armgen" / "data" / "sim" / "scenarios" / "task04_gravity_compensation.yaml"
    proc = _armgen(installed, "sim", "run", str(scenario), "--out", str(tmp_path / "installed"), check=False)
    assert proc.returncode == 0, proc.stderr
    assert any((Path(env["ARMGEN_BUILD"]) / "sim").rglob("libsim_arm3.so"))
    subprocess.run(
        [
            sys.executable,
            "-m",
            "sim",
            "run",
            str(ROOT / "sim" / "scenarios" / scenario.name),
            "--out",
            str(tmp_path / "checkout"),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    assert (tmp_path / "installed" / "trajectory.csv").read_bytes() == (
        tmp_path / "checkout" / "trajectory.csv"
    ).read_bytes()


def test_every_package_of_the_checkout_is_in_the_wheel(installed):
    """Each folder of the checkout's armgen, derive, sim and firmware holding an __init__.py is installed:
    a new subpackage left out of pyproject.toml's package list fails here, not on a user's machine."""
    site = installed[0]
    packages = sorted(
        str(p.parent.relative_to(ROOT))
        for top in ("armgen", "derive", "sim", "firmware")
        for p in (ROOT / top).rglob("__init__.py")
        if "__pycache__" not in p.parts
    )
    missing = [p for p in packages if not (site / p / "__init__.py").is_file()]
    assert missing == []


def test_installed_firmware_check_runs_from_the_package(installed):
    """`armgen firmware` of an installed armgen, from an unrelated directory: the report's arm generated
    into the build cache, its recorded run built for the Cortex-M4F with the package's own driver sources
    and make rules (firmware/build.mk), run under QEMU and matched with the host; everything it writes is
    under $ARMGEN_BUILD (a driver file or template missing from the wheel fails the build)."""
    site, _, env, cwd = installed
    proc = _armgen(installed, "firmware", "--max-steps", "51", check=False)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr[-2000:])
    assert "firmware check passed" in proc.stdout
    figures = Path(env["ARMGEN_BUILD"]) / "firmware" / "arm3" / "figures.json"
    assert json.loads(figures.read_text(encoding="utf-8"))["ok"] is True
    assert sorted(p.name for p in cwd.iterdir()) == []
