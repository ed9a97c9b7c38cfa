"""Shared pytest setup: only generic things belong here.

The repository root goes on sys.path so that `import derive` (and later the
generated packages) works however pytest is started (`pytest`, `python -m
pytest`, from any directory).
"""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="session", autouse=True)
def spatial_bank(request, tmp_path_factory):
    """The spatial arms (tests/spatial_helpers.Bank) generated once for every test module that uses them;
    autouse, so that their generation starts with the session and overlaps the other tests (a session
    without spatial tests starts nothing)."""
    import spatial_helpers

    bank = spatial_helpers.Bank.for_session(request.session, tmp_path_factory.mktemp("spatial"))
    yield bank
    bank.close()


@pytest.fixture(scope="session")
def arm4_generated(tmp_path_factory):
    """robots/planar4.yaml generated once per session by the documented command, `python -m derive --robot
    robots/planar4.yaml --out DIR`, into a temporary DIR that the tests using it only read (the codegen
    tests of tests/test_codegen_arm4.py, the firmware of tests/test_firmware_other_robot.py)."""
    import subprocess

    out = tmp_path_factory.mktemp("arm4") / "generated"
    cmd = [sys.executable, "-m", "derive", "--robot", str(ROOT / "robots" / "planar4.yaml"), "--out", str(out)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
    return out
