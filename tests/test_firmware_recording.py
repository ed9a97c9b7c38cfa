"""The firmware recorder's sampling: more rows than --max-steps keeps evenly spaced rows across the run.

firmware/record_inputs.py keeps at most max_steps rows of a trajectory.csv:
every stride-th row from the first, and the last, so the recording spans the
run. Each kept row holds the measured state (q_meas, dq_meas) and the applied
torque of that row, rounded once to float, and dt, the time to the next kept
row (the last row repeats the previous interval). The Makefile's own recording
(401 rows, --max-steps 401) never samples, so these tests are the only ones
that run that path. A recorder that kept the first max_steps rows, dropped the
run's end, or took dt from the wrong rows fails them.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from firmware.record_inputs import build_recording, load_recording, main, read_trajectory
from sim.run import simulate
from sim.scenario import load_scenario
from sim.trajectory import read_csv, write_csv

ROOT = Path(__file__).resolve().parents[1]
FIRMWARE_SCENARIO = ROOT / "firmware" / "scenarios" / "task10_wall_complete_control.yaml"
API = ROOT / "generated" / "api" / "arm3.json"
N = 3
GAINS = {
    "x_d": [0.0, 0.5],
    "K": 40 * np.eye(2),
    "D": 50 * np.eye(2),
    "D_null": 5 * np.eye(N),
    "k_s": 0.01,
    "m_threshold": 0.0732,
    "eps": 1e-6,
    "lam": 0.01,
    "b": np.ones(N),
    "K_I": 10 * np.eye(N),
}


def _recorder_args(trajectory, out, max_steps) -> list[str]:
    """python -m firmware.record_inputs's arguments for the firmware scenario's run."""
    return [
        "--api",
        str(API),
        "--scenario",
        str(FIRMWARE_SCENARIO),
        "--trajectory",
        str(trajectory),
        "--out",
        str(out),
        "--max-steps",
        str(max_steps),
    ]


def synthetic_csv(path: Path, rows: int) -> dict[str, np.ndarray]:
    """A trajectory.csv whose rows are all different, with uneven time steps (so dt must come
    from the kept rows' times) and true-state columns q, dq that differ from the measured ones
    (the recorder must take q_meas, dq_meas). Written with 17 digits: the CSV is exact."""
    rng = np.random.default_rng(20240611)
    i = np.arange(rows)
    cols = {"t": 1e-3 * i + 2e-4 * np.sin(i)}  # steps 0.6..1.4 ms, increasing
    for group in ("q", "dq", "tau", "q_meas", "dq_meas"):
        values = rng.normal(size=(rows, N))
        for j in range(N):
            cols[f"{group}{j + 1}"] = values[:, j]
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, np.column_stack(list(cols.values())), delimiter=",", fmt="%.17g")
    return {"t": cols["t"]} | {
        g: np.column_stack([cols[f"{g}{j + 1}"] for j in range(N)]) for g in ("q_meas", "dq_meas", "tau")
    }


def kept_indices(rec, t: np.ndarray) -> np.ndarray:
    """The trajectory rows a recording holds, from its dt column: row 0, then each dt on."""
    times = t[0] + np.concatenate([[0.0], np.cumsum(rec.arrays["dt"][:-1, 0], dtype=np.float64)])
    idx = np.abs(t[None, :] - times[:, None]).argmin(axis=1)  # nearest row (float dt drifts ~1e-7 s)
    assert np.abs(t[idx] - times).max() < 1e-5, "the kept rows' dt do not land on the trajectory's rows"
    return idx


def check_sampling(rec, source: dict[str, np.ndarray], max_steps: int) -> None:
    """The facts of the module docstring, against the trajectory the recording came from."""
    t, rows = source["t"], source["t"].size
    idx = kept_indices(rec, t)
    assert rec.steps <= max_steps, f"{rec.steps} rows kept, max_steps {max_steps}"
    assert rec.steps > max_steps // 2, f"only {rec.steps} of the {max_steps} allowed rows kept"
    assert idx[0] == 0 and idx[-1] == rows - 1, (
        f"kept rows {idx[0]}..{idx[-1]} do not span the run's rows 0..{rows - 1}"
    )
    gaps = np.diff(idx)
    assert np.all(gaps[:-1] == gaps[0]) and 0 < gaps[-1] <= gaps[0], f"uneven spacing: gaps {np.unique(gaps)}"
    for name, column in (("q", "q_meas"), ("dq", "dq_meas"), ("tau", "tau")):
        want = source[column][idx].astype(np.float32)
        assert np.array_equal(rec.arrays[name], want), f"{name} of a kept row is not {column} at its index"
    dt = np.diff(t[idx]).astype(np.float32)
    assert np.array_equal(rec.arrays["dt"][:-1, 0], dt), "dt of a row is not the time to the next kept row"
    assert rec.arrays["dt"][-1, 0] == dt[-1], "the last row's dt does not repeat the previous interval"


@pytest.mark.parametrize("rows, max_steps", [(1000, 300), (1001, 101), (4001, 401), (57, 2), (9, 8)])
def test_synthetic_trajectory_is_sampled_across_the_run(tmp_path, rows, max_steps):
    source = synthetic_csv(tmp_path / "trajectory.csv", rows)
    traj = read_trajectory(tmp_path / "trajectory.csv", N)
    rec = build_recording(traj, N, GAINS, max_steps, "synthetic")
    check_sampling(rec, source, max_steps)
    assert np.array_equal(rec.arrays["K_I"], np.broadcast_to(np.float32(10 * np.eye(N).ravel()), (rec.steps, N * N)))


@cache
def _firmware_run():
    """The firmware's Task 10 wall run (4 s at 1 ms), every step: 4001 rows."""
    scenario = load_scenario(FIRMWARE_SCENARIO)
    return simulate(scenario).trajectory


@pytest.mark.parametrize("max_steps", [401, 250])
def test_real_run_recorded_through_the_cli_keeps_rows_across_the_run(tmp_path, max_steps):
    """All 4001 rows of the simulated run go in; the CLI keeps <= max_steps of them: 401 gives
    every 10th row (the 10 ms recording the firmware uses), 250 every 17th plus the last."""
    csv_path = tmp_path / "trajectory.csv"
    write_csv(_firmware_run(), csv_path)
    columns = read_csv(csv_path)  # sim's own reader: the values as the CSV holds them
    source = {"t": columns["t"]} | {
        g: np.column_stack([columns[f"{g}{j + 1}"] for j in range(N)]) for g in ("q_meas", "dq_meas", "tau")
    }
    assert source["t"].size == 4001
    out = tmp_path / "recording"
    assert main(_recorder_args(csv_path, out, max_steps)) == 0
    rec = load_recording(out / "recording.npz")
    check_sampling(rec, source, max_steps)
    if max_steps == 401:
        assert np.array_equal(kept_indices(rec, source["t"]), np.arange(0, 4001, 10))


@pytest.mark.parametrize("max_steps", ["1", "0", "-5"])
def test_a_max_steps_below_two_is_refused_in_one_line_before_any_work(tmp_path, capsys, max_steps):
    """A recording holds the run's first and last rows: --max-steps < 2 exits 2 with one line, writes nothing."""
    out = tmp_path / "recording"
    assert main(_recorder_args(tmp_path / "none.csv", out, max_steps)) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: --max-steps: must be >= 2, got {max_steps}", err
    assert not out.exists()
