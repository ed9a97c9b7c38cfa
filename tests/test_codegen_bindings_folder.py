"""Bindings of any robot in any folder: `python -m derive.bindings --out DIR` builds
DIR/python/lib<robot>.so beside DIR/python/<robot>_c.py, which loads it from there with no path given;
`make bindings ROBOT=FILE` does the same in build/robots/<name>/ and leaves generated/ alone.

Oracles: the 2-link arm's mass matrix and gravity torque in closed form (independent of the
derivation), the numpy module generated beside the bindings, the folder's armgen manifest (sha256 of
the library), and git (tracked files and generated/ unchanged by make).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import codegen_helpers as h
import numpy as np

from armgen.modules import import_generated

PY = h.ROOT / ".venv" / "bin" / "python"
SEED = 2024
RTOL = 1e-12
L1, M1, R1, I1 = 1 / 2, 2.0, 1 / 4, 1 / 24  # the robot file below, link 1
L2, M2, R2, I2 = 2 / 5, 1.0, 1 / 5, 1 / 75  # link 2
G = 9.81


def robot_file(folder: Path, name: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(
        f"name: {name}\ngravity: {G}\nlinks:\n"
        '  - {length: "1/2", mass: 2, com: "1/4", inertia: "1/24", damping: 0.5}\n'
        '  - {length: "2/5", mass: 1, com: "1/5", inertia: "1/75", damping: 0.5}\n'
    )
    return path


def closed_form(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) and g(q) of a 2-link planar arm (rods about their centres of mass, gravity along -y)."""
    c2 = np.cos(q[:, 1])
    m11 = I1 + I2 + M1 * R1**2 + M2 * (L1**2 + R2**2 + 2 * L1 * R2 * c2)
    m12 = I2 + M2 * (R2**2 + L1 * R2 * c2)
    m22 = np.full_like(c2, I2 + M2 * R2**2)
    M = np.stack([np.stack([m11, m12], -1), np.stack([m12, m22], -1)], -2)
    c1, c12 = np.cos(q[:, 0]), np.cos(q[:, 0] + q[:, 1])
    g = np.stack([G * ((M1 * R1 + M2 * L1) * c1 + M2 * R2 * c12), G * M2 * R2 * c12], -1)
    return M, g


def assert_agree(got, want, what: str) -> None:
    err = np.max(np.abs(got - want)) / np.max(np.abs(want))
    assert err <= RTOL, f"{what}: normwise relative difference {err:.3g} > {RTOL}"


def check_bindings_beside_themselves(out: Path, name: str) -> None:
    """The bindings' default library is out/python/lib<name>.so, and with it mass_matrix and gravity_torque
    equal the closed form and the numpy module of the same folder."""
    bindings = import_generated(out / "python" / f"{name}_c.py", f"_folder_{name}_bindings")
    numpy_module = import_generated(out / "python" / f"{name}.py", f"_folder_{name}_numpy")
    assert bindings.DEFAULT_LIBRARY == (out / "python" / f"lib{name}.so").resolve()
    q = np.random.default_rng(SEED).uniform(-np.pi, np.pi, (64, 2))
    M, g = closed_form(q)
    for fn, want in (("mass_matrix", M), ("gravity_torque", g)):
        got = getattr(bindings, fn)(q)  # no load(): the library beside the bindings
        assert_agree(got, want, f"{name} bindings {fn} vs the closed form")
        assert_agree(got, getattr(numpy_module, fn)(q), f"{name} bindings {fn} vs the numpy module")


def test_one_command_builds_the_library_beside_the_bindings_of_a_fresh_folder(tmp_path):
    """After `python -m derive --out DIR` and `python -m derive.bindings --out DIR`, DIR/python/<robot>_c.py
    works with no path (its library is DIR/python/lib<robot>.so, listed with its sha256 in the folder's
    bindings-<robot> manifest), and regenerating into DIR is not refused and keeps the library. Fails if
    the bindings look elsewhere, the library is written outside armgen's manifests, or derive then
    refuses the folder."""
    robot, out = robot_file(tmp_path, "duo"), tmp_path / "out"
    h.run([PY, "-m", "derive", "--robot", robot, "--out", out], cwd=h.ROOT)
    proc = h.run([PY, "-m", "derive.bindings", "--out", out], cwd=h.ROOT)
    lib = out / "python" / "libduo.so"
    assert f"wrote {lib}" in proc.stdout, proc.stdout
    manifest = json.loads((out / ".armgen" / "bindings-duo.json").read_text())
    assert manifest["files"] == {"python/libduo.so": hashlib.sha256(lib.read_bytes()).hexdigest()}, manifest
    check_bindings_beside_themselves(out, "duo")
    before = lib.read_bytes()
    h.run([PY, "-m", "derive", "--robot", robot, "--out", out], cwd=h.ROOT)
    assert lib.read_bytes() == before, "a regeneration replaced or removed the bindings' library"


def test_bindings_command_refuses_a_folder_without_a_generated_robot_in_one_line(tmp_path):
    """A folder no derive wrote into: one line naming the folder and --out, exit status 2, nothing written."""
    out = tmp_path / "empty"
    out.mkdir()
    proc = subprocess.run(
        [str(PY), "-m", "derive.bindings", "--out", str(out)], cwd=h.ROOT, capture_output=True, text=True
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith(f"error: {out}: --out: "), proc.stderr
    assert not any(out.iterdir()), sorted(p.name for p in out.iterdir())


def snapshot() -> tuple[str, dict[str, str]]:
    """git status of the repository and the sha256 of every file under generated/ (ignored ones too)."""
    status = h.run(["git", "-C", h.ROOT, "status", "--porcelain", "--untracked-files=all"]).stdout
    files = {
        p.relative_to(h.GENERATED).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(h.GENERATED.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }
    return status, files


def test_make_bindings_for_another_robot_builds_in_build_and_leaves_generated_alone(tmp_path):
    """`make bindings ROBOT=FILE` for a robot other than the default generates into build/robots/<name>/
    and builds its library there (which its bindings then load from beside themselves); git status and
    every byte under generated/ are unchanged. Fails if another ROBOT regenerates into generated/."""
    name = "duo_make"
    robot = robot_file(tmp_path, name)
    out = h.ROOT / "build" / "robots" / name
    leftovers = [out, out.with_suffix(".stamp"), h.ROOT / "build" / f"bindings-{name}.options"]
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    before = snapshot()
    try:
        h.run(["make", "-s", "--no-print-directory", "-C", h.ROOT, "bindings", f"ROBOT={robot}"], env=env)
        assert snapshot() == before, "make bindings ROBOT=... changed tracked files or generated/"
        check_bindings_beside_themselves(out, name)
    finally:
        for path in leftovers:
            if path.is_dir():
                shutil.rmtree(path)
            elif path.exists():
                path.unlink()
