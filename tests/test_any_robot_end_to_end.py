"""Any robot, any folder, and a spec that grew: the whole toolchain from one empty folder.

A robot file of its own (not the report's arm's values) is generated into an
empty temporary folder by a spec with two functions more than
derive/codegen/spec.py builds (tests/spec_extension.py: a model term
kinetic_energy and a controller joint_damping_gravity; every process of the
test builds that spec). With no edit anywhere else, and only the documented
commands (``python -m derive --robot FILE --out DIR`` first):

- ``python -m derive.bindings --out DIR`` builds the bindings' library beside them; they evaluate both
  new functions (oracles: 1/2 dq.M dq and -K_d dq + g from the bindings' own M and g, and the numpy module);
- ``python -m sim run SCENARIO --generated DIR`` runs the new controller in the C loop (oracle: the
  recorded torque is the numpy module's law at the measured state), and refuses a K_d beyond the sampled
  damping limit in one line, the new law's damping read off its generated function;
- ``make firmware ... FW_GEN_DIR=DIR/c`` records that run, builds the firmware, runs it under QEMU with the
  new controller as its step and the new model term among its calls, and matches the host within the bound;
- the repository's tracked files (and generated/) are untouched: git status is the same before and after.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from spec_extension import ADDED_CONTROLLER, ADDED_MODEL_TERM, extended_environment

from armgen.modules import import_generated

ROOT = Path(__file__).resolve().parents[1]
NAME = "fresh3"
ROBOT = f"""name: {NAME}
gravity: 9.81
links:
  - {{length: 0.4, mass: 2.5, com: 0.2, inertia: 0.03, damping: 0.5}}
  - {{length: 0.35, mass: 2.0, com: 0.15, inertia: 0.02, damping: 0.5}}
  - {{length: 0.25, mass: 1.0, com: 0.1, inertia: 0.01, damping: 0.5}}
"""
K_D = 4.0
SCENARIO = f"""title: a controller the spec gained, on a robot of its own
robot: robot.yaml
duration: 1.0
dt: 0.001
output_every: 0.01
q0_deg: [30, -40, 20]
dq0: [1.0, -1.0, 0.5]
controller:
  type: {ADDED_CONTROLLER}
  K_d: {K_D}
observer: {{K_I: 10}}
"""


def _git_status() -> str:
    return subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout


def _run(cmd) -> subprocess.CompletedProcess:
    """A documented command, in a process whose derive builds the extended spec."""
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=extended_environment())
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def test_a_fresh_robot_with_an_added_function_runs_everywhere_from_its_own_folder(tmp_path):
    before = _git_status()
    robot_file = tmp_path / "robot.yaml"
    robot_file.write_text(ROBOT, encoding="utf-8")
    (tmp_path / "scenario.yaml").write_text(SCENARIO, encoding="utf-8")
    gen = tmp_path / "gen"
    _run([sys.executable, "-m", "derive", "--robot", str(robot_file), "--out", str(gen)])
    api = json.loads((gen / "api" / f"{NAME}.json").read_text(encoding="utf-8"))
    assert {ADDED_MODEL_TERM, ADDED_CONTROLLER} <= {f["name"] for f in api["functions"]}
    assert api["controllers"][-1]["name"] == ADDED_CONTROLLER

    # bindings: the library beside them, one command
    _run([sys.executable, "-m", "derive.bindings", "--out", str(gen)])
    assert (gen / "python" / f"lib{NAME}.so").is_file()
    bindings = import_generated(gen / "python" / f"{NAME}_c.py")
    numpy_module = import_generated(gen / "python" / f"{NAME}.py")
    rng = np.random.default_rng(11)
    q, dq = rng.uniform(-np.pi, np.pi, (50, 3)), rng.uniform(-2.0, 2.0, (50, 3))
    k_d = np.diag([3.0, 2.0, 1.0]) + 0.1
    m = bindings.mass_matrix(q)
    np.testing.assert_allclose(
        bindings.kinetic_energy(q, dq), 0.5 * np.einsum("bi,bij,bj->b", dq, m, dq), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(
        bindings.joint_damping_gravity(q, dq, k_d), -dq @ k_d.T + bindings.gravity_torque(q), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(bindings.kinetic_energy(q, dq), numpy_module.kinetic_energy(q, dq), rtol=1e-12)

    # simulator: the new controller in the C loop, from the generated folder
    out = tmp_path / "run"
    _run(
        [
            sys.executable,
            "-m",
            "sim",
            "run",
            str(tmp_path / "scenario.yaml"),
            "--generated",
            str(gen),
            "--out",
            str(out),
        ]
    )
    with open(out / "trajectory.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 101
    col = lambda prefix: np.array([[float(r[f"{prefix}{i + 1}"]) for i in range(3)] for r in rows])  # noqa: E731
    q_meas, dq_meas, tau = col("q_meas"), col("dq_meas"), col("tau")
    want = numpy_module.joint_damping_gravity(q_meas, dq_meas, K_D * np.eye(3))
    np.testing.assert_allclose(tau, want, rtol=1e-9, atol=1e-9)
    assert np.abs(dq_meas[-1]).max() < np.abs(dq_meas[0]).max()  # the damping law slows the arm

    # the sampled damping limit is checked for the new law too (its K_d read off the generated function)
    (tmp_path / "too_stiff.yaml").write_text(SCENARIO.replace(f"K_d: {K_D}", "K_d: 5000"), encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "sim", "run", str(tmp_path / "too_stiff.yaml"), "--generated",
                           str(gen), "--out", str(tmp_path / "stiff")], cwd=ROOT, capture_output=True, text=True,
                          env=extended_environment())  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "controller.K_d: breaks the sampled damping limit at q0" in proc.stderr, proc.stderr

    # firmware: recorded, built, run under QEMU, compared with the host
    build = tmp_path / "fw"
    proc = _run(
        [
            "make",
            "--no-print-directory",
            "firmware",
            f"ROBOT={robot_file}",
            f"FW_GEN_DIR={gen / 'c'}",
            f"FW_BUILD={build}",
            f"FW_SCENARIO={tmp_path / 'scenario.yaml'}",
            "FW_MAX_STEPS=51",
        ]
    )
    assert "firmware check passed" in proc.stdout, proc.stdout[-2000:]
    figures = json.loads((build / "figures.json").read_text(encoding="utf-8"))
    for variant in ("params", "folded"):
        labels = set(figures["comparison"][variant])
        assert ADDED_MODEL_TERM in labels and "control_step" in labels, sorted(labels)
    assert _git_status() == before, "the run changed the repository's files (git status differs)"
