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

# `make test` runs the suite on pytest-xdist workers with --dist loadscope and the scopes below: every
# test module is a scope of its own (all its tests on one worker, its module fixtures built once), except
# that the modules named here share one: they use one session fixture (arm4_generated; the arm3 bindings
# libraries that codegen_helpers compiles once per process), or one of them checks that a folder the
# others write to (the simulator's cache) is left unchanged while it runs. (xdist's own --dist loadgroup
# would take marks instead, but with pytest 9.2 it groups nothing: it renames items through Node._nodeid,
# which pytest 9.2 no longer reads, so every test became a group of its own; pytest-xdist issue 1386.)
SHARED_SCOPES = {
    "test_codegen_arm4": "arm4",
    "test_firmware_other_robot": "arm4",
    "test_sim_manifest": "arm4",
    "test_sim_other_robot": "arm4",
    "test_codegen_make_bindings": "arm3-bindings",
    "test_codegen_equality": "arm3-bindings",
    "test_nan_inputs": "arm3-bindings",
}


def xdist_scope(nodeid: str) -> str:
    """The xdist scope of a test: its module's name, or the shared scope SHARED_SCOPES gives the module."""
    module = Path(nodeid.split("::", 1)[0]).stem
    return SHARED_SCOPES.get(module, module)


@pytest.hookimpl(tryfirst=True, optionalhook=True)  # before xdist's own scheduler choice
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue("dist") != "loadscope":
        return None
    renamed = [m for m in SHARED_SCOPES if not (ROOT / "tests" / f"{m}.py").is_file()]
    if renamed:  # a stale name would silently split its modules over the workers again
        raise pytest.UsageError(f"tests/conftest.py: SHARED_SCOPES: no test module {', '.join(renamed)}")
    from xdist.scheduler import LoadScopeScheduling

    class ModuleScopes(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return xdist_scope(nodeid)

    return ModuleScopes(config, log)


@pytest.fixture(scope="session", autouse=True)
def spatial_bank(request, tmp_path_factory):
    """The spatial arms (tests/spatial_helpers.Bank) generated once for every test module that uses them;
    autouse, so that their generation starts with the session and overlaps the other tests (a session
    without spatial tests starts nothing)."""
    import spatial_helpers

    bank = spatial_helpers.Bank.for_session(request.session, tmp_path_factory)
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
