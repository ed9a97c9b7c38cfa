"""The firmware for a robot other than the report's arm, from its own folders.

robots/planar4.yaml (arm4, 4 links) is generated into an empty temporary
folder (the session's `arm4_generated`, tests/conftest.py: `python -m derive
--robot robots/planar4.yaml --out DIR`, read only), and the one documented
command (firmware/README.md)

    make firmware ROBOT=robots/planar4.yaml FW_GEN_DIR=DIR/c FW_BUILD=B FW_SCENARIO=...

simulates firmware/scenarios/arm4_wall_complete_control.yaml, records it with
the tables of DIR/api/arm4.json, builds both firmware variants and the host
reference for 4 links, runs them under QEMU and compares every output with
its rounding bound. Facts checked: the check passes; the driver called every
stateless function of the manifest whose inputs the recording holds (worked
out here from the manifest and the recording, not from the driver's tables),
plus the controller step and the observer; nothing of the repository's
tracked files changed (git status is the same before and after).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np

from firmware.record_inputs import load_recording

ROOT = Path(__file__).resolve().parents[1]
ROBOT_FILE = "robots/planar4.yaml"
SCENARIO = "firmware/scenarios/arm4_wall_complete_control.yaml"


def _git_status() -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, check=True, capture_output=True, text=True).stdout


def test_four_link_firmware_builds_runs_and_matches_the_host_from_its_own_folders(tmp_path, arm4_generated):
    before = _git_status()
    gen, build = arm4_generated, tmp_path / "build"
    proc = subprocess.run(
        [
            "make",
            "--no-print-directory",
            "firmware",
            f"ROBOT={ROBOT_FILE}",
            f"FW_GEN_DIR={gen / 'c'}",
            f"FW_BUILD={build}",
            f"FW_SCENARIO={SCENARIO}",
            "FW_MAX_STEPS=101",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, f"make firmware for {ROBOT_FILE} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    assert "firmware check passed" in proc.stdout, proc.stdout[-2000:]

    api = json.loads((gen / "api" / "arm4.json").read_text())
    rec = load_recording(build / "recording" / "recording.npz")
    assert rec.dof == 4 and api["dof"] == 4 and rec.arrays["q"].shape == (rec.steps, 4)
    recorded = set(rec.arrays)
    expected = {
        fn["name"] for fn in api["functions"] if not fn["uses_state"] and {a["name"] for a in fn["inputs"]} <= recorded
    }
    figures = json.loads((build / "figures.json").read_text())
    assert figures["ok"] is True
    for variant in ("params", "folded"):
        labels = set(figures["comparison"][variant])
        missing = expected - labels
        assert not missing, (
            f"{variant}: the driver did not call {sorted(missing)} though the recording has their inputs"
        )
        step = {"control_step", "observer_init_sigma", "observer_init_tau_hat", "observer_sigma", "observer_tau_hat"}
        assert step <= labels, f"{variant}: controller step outputs missing: {sorted(step - labels)}"
        widths = figures["comparison"][variant]["mass_matrix"]["entries"]
        assert widths == 16 * rec.steps, f"mass_matrix compared {widths} entries, 4 x 4 x {rec.steps} expected"
        ratio = max(x["max_ratio"] for x in figures["comparison"][variant].values())
        assert 0.0 < ratio <= 1.0 + 2.0**-20, f"{variant}: largest |fw - host| / bound {ratio}"
    assert np.max(np.abs(rec.arrays["tau"])) > 0.0
    assert _git_status() == before, "the run changed the repository's tracked files (git status differs)"
