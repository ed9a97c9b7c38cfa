"""python -m derive on URDF files: byte-for-byte repeatable output, one-line errors that write nothing.

The generated code of a spatial chain is a product like the planar arm's: the same file twice, under
different hash seeds (SymPy's set and dict orders follow them), gives the same bytes. A bad file or a
bad chain choice is one line on stderr, exit status 2, and the output folder untouched.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MIXED4 = ROOT / "tests" / "data" / "urdf" / "mixed4.urdf"  # prismatic, fixed, unaligned axes, odd rpy
MIXED4_ARGS = ["--tip", "tcp", "--lock", "flap_joint", "--name", "mixed4"]


def _derive(args, seed="0", cwd=ROOT):
    env = dict(os.environ, PYTHONHASHSEED=seed)
    return subprocess.run(
        [sys.executable, "-m", "derive", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )


def _digest(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_generation_is_byte_for_byte_repeatable(tmp_path):
    """Generating the mixed chain under PYTHONHASHSEED 0 and 1 gives identical files (a set or dict
    order leaking into the output, e.g. the order of a program's names, makes them differ)."""
    first, second = tmp_path / "a", tmp_path / "b"
    for out, seed in ((first, "0"), (second, "1")):
        proc = _derive(["--robot", str(MIXED4), *MIXED4_ARGS, "--out", str(out)], seed)
        assert proc.returncode == 0, proc.stderr
    a, b = _digest(first), _digest(second)
    assert a.keys() == b.keys(), f"different files: {sorted(a.keys() ^ b.keys())}"
    differing = [name for name in a if a[name] != b[name]]
    assert not differing, f"files differ between hash seeds: {differing}"
    assert (first / "c" / "mixed4.c").stat().st_size > 0


def test_bad_urdf_is_one_line_and_writes_nothing(tmp_path):
    """A URDF with an unknown parent link is refused in one line naming the file and the joint, exit
    status 2, and the output folder (holding a file of the user's) is left exactly as it was."""
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        '<robot name="bad"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="nowhere"/><child link="b"/></joint></robot>'
    )
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("the user's")
    proc = _derive(["--robot", str(bad), "--out", str(out)])
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert str(bad) in lines[0] and "joint[j]" in lines[0], lines[0]
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"]
    assert (out / "mine.txt").read_text() == "the user's"


def test_chain_options_apply_to_urdf_only():
    """--tip (like --base, --lock, --gravity, --name) on a planar YAML robot is a usage error, not ignored."""
    proc = _derive(["--robot", str(ROOT / "robots" / "planar3.yaml"), "--tip", "tcp"])
    assert proc.returncode == 2
    assert "--tip applies to URDF files only" in proc.stderr


def test_unknown_tip_names_the_field(tmp_path):
    """An unknown --tip is one line naming the tip, and nothing is written."""
    out = tmp_path / "out"
    proc = _derive(["--robot", str(MIXED4), "--tip", "no_such_link", "--out", str(out)])
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "no_such_link" in proc.stderr
    assert not out.exists() or not any(out.iterdir())
