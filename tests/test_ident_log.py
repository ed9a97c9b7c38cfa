"""Bad logs for `python -m ident fit`: one line FILE: FIELD: PROBLEM, exit status 2, nothing written.

A good synthetic log (tau = Y_b theta_b of the report's arm along sinusoids, exact ddq columns) is fitted
once into the output folder; each bad log is then refused with that folder left byte for byte as it was
(tests/test_output_safety.py's snapshot), and a fresh folder is not created.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from test_output_safety import snapshot

from derive.robot import load_robot
from ident import cli
from ident.fit import identification
from ident.log import UNIFORM_TOLERANCE, joint_columns, write_columns
from ident.physical import prior_theta
from sim.model import GeneratedModel

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "robots" / "planar3.yaml"


def synthetic(rows: int = 2000, dt: float = 1e-3, seed: int = 3):
    """(columns, theta_b): a seeded multi-sine run of the report's arm, tau = Y theta exactly."""
    robot = load_robot(ROBOT)
    model = GeneratedModel(robot)
    rng = np.random.default_rng(seed)
    t = np.arange(rows) * dt
    amp, w = rng.uniform(0.3, 0.7, (3, 3)), 2 * np.pi * np.array([0.7, 1.3, 2.9])
    phase = rng.uniform(0, 2 * np.pi, (3, 3))
    arg = w * t[:, None, None] + phase
    q = (amp * np.sin(arg)).sum(-1)
    dq = (amp * w * np.cos(arg)).sum(-1)
    ddq = (-amp * w**2 * np.sin(arg)).sum(-1)
    theta = prior_theta(robot) + np.r_[np.zeros(9), [0, 0.3, 0.05] * 3]
    tau = np.einsum("bij,j->bi", model.torque_regressor(q, dq, ddq), theta)
    cols = [("t", t)] + joint_columns("q", q) + joint_columns("dq", dq) + joint_columns("ddq", ddq)
    return cols + joint_columns("tau", tau), identification(model).K @ theta


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ident_log")
    cols, _ = synthetic()
    good = tmp / "good.csv"
    write_columns(good, "arm3", cols)
    out = tmp / "out"
    assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(good), "--out", str(out), "--min-speed", "0"]) == 0
    return tmp, cols, out


def _edit(cols, name, fn):
    return [(n, fn(c.copy()) if n == name else c) for n, c in cols]


def _text_with(path: Path, cols, robot="arm3", cell=None) -> Path:
    write_columns(path, robot, cols)
    if cell is not None:
        row, col, text = cell
        lines = path.read_text().splitlines()
        k = row + (2 if robot else 1)
        cells = lines[k].split(",")
        cells[col] = text
        lines[k] = ",".join(cells)
        path.write_text("\n".join(lines) + "\n")
    return path


CASES = {
    "missing column": (lambda c: [x for x in c if x[0] != "tau2"], {}, "tau2: missing"),
    "non-numeric cell": (lambda c: c, {"cell": (7, 4, "abc")}, "dq1: row 8 (line 10): 'abc' is not a number"),
    "NaN cell": (lambda c: _edit(c, "q2", lambda v: np.where(np.arange(v.size) == 5, np.nan, v)), {}, "q2: row 6"),
    "time not increasing": (
        lambda c: _edit(c, "t", lambda v: np.where(np.arange(v.size) == 100, v[98], v)),
        {},
        "t: not increasing at row 101",
    ),
    "time not uniform": (
        lambda c: _edit(c, "t", lambda v: v + np.where(np.arange(v.size) >= 300, 3 * UNIFORM_TOLERANCE * 1e-3, 0)),
        {},
        "t: not uniformly sampled: step",
    ),
    "too few samples": (lambda c: [(n, v[:5]) for n, v in c], {}, "rows are too few for 15 base parameters"),
    "joint count": (
        lambda c: [x for x in c if not x[0].endswith("3")],
        {},
        "q3: the log has 2 joints (q1..q2), the robot file",
    ),
    "robot name": (lambda c: c, {"robot": "arm4"}, "robot: the log was recorded on robot 'arm4'"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_log_is_refused_in_one_line_and_nothing_is_written(fitted, case, capsys):
    """Each defect of the issue (and the cells and timing the fit relies on) gives exit status 2 and one
    line naming the file, the column and the problem; the earlier output is untouched and a new output
    folder is never created. A check that is missing lets the fit run (and write), or fail with a traceback."""
    tmp, cols, out = fitted
    change, kw, expected = CASES[case]
    bad = _text_with(tmp / f"{case.replace(' ', '_')}.csv", change(cols), **kw)
    before = snapshot(out)
    capsys.readouterr()
    assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(bad), "--out", str(out), "--min-speed", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"error: {bad}: "), err
    assert expected in err, err
    assert snapshot(out) == before
    fresh = tmp / f"fresh_{case.replace(' ', '_')}"
    assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(bad), "--out", str(fresh), "--min-speed", "0"]) == 2
    assert not fresh.exists()


def test_a_users_folder_is_refused_and_a_rerun_replaces_only_its_own_files(fitted, tmp_path, capsys):
    """The output folder follows armgen/output.py: a folder holding a user's file is refused before any work
    (the file kept), and a second fit into the tool's own folder replaces fit.json but keeps the manifest's
    other owners and adds nothing else."""
    tmp, cols, out = fitted
    good = tmp / "good.csv"
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_text("keep me")
    assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(good), "--out", str(user), "--min-speed", "0"]) == 2
    assert "holds files no armgen manifest lists (notes.txt)" in capsys.readouterr().err
    assert sorted(p.name for p in user.iterdir()) == ["notes.txt"]
    assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(good), "--out", str(out), "--min-speed", "0"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".armgen", "arm3.yaml", "fit.json", "validation.png"]


def test_the_columns_read_are_the_measured_ones_by_default_and_the_true_ones_on_request(fitted, tmp_path):
    """--q auto takes q_meas/dq_meas when a log has them (a simulator's log: what sensors gave), --q q the
    plant's own; fit.json names the columns read."""
    import json

    _, cols, _ = fitted
    extra = [(n.replace("q", "q_meas", 1) if n[0] == "q" else n.replace("dq", "dq_meas"), v) for n, v in cols]
    extra = [(n, v) for n, v in extra if n.startswith(("q_meas", "dq_meas"))]
    log = tmp_path / "both.csv"
    write_columns(log, "arm3", cols + extra)
    for q, want in (("auto", "q_meas"), ("q", "q")):
        out = tmp_path / f"out_{q}"
        assert cli.main(["fit", "--robot", str(ROBOT), "--log", str(log), "--q", q, "--out", str(out)]) == 0
        doc = json.loads((out / "fit.json").read_text())
        assert doc["columns"]["q"] == want and doc["columns"]["dq"] == "d" + want
