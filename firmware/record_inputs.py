"""Recorded input sequence for the firmware, from a host simulation.

python -m firmware.record_inputs --scenario S.yaml --trajectory trajectory.csv --out DIR [--force]

Takes the states the controller saw (q_meas, dq_meas: state plus noise), the
applied torque and the time of each row of a simulated run, and the targets
and gains of its scenario, and keeps at most --max-steps rows spanning the
run: every stride-th row from the first, and the last.
Every value is rounded once to the nearest float here, so the target (float)
and the host reference (double) start from identical inputs and their
difference is the arithmetic alone. The observer step dt of a row is the
time to the next kept row (the last row repeats the previous interval).

Writes, in one transaction (armgen/output.py: all three files or none; only
files of its manifest DIR/.armgen/firmware-recording.json are ever replaced):
    DIR/recording.c         const struct fw_step fw_recording[] (C99 hex floats; templates/firmware/)
    DIR/fw_recording_dof.h  the link count the data was written for
    DIR/recording.npz       the same float32 arrays, for the host-side checks
Every problem is one line naming the file, the field and the problem.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armgen.output import OutputError, OutputFolder
from armgen.templates import render

DEFAULT_MAX_STEPS = 300
# Fields of struct fw_step (firmware/fw_recording.h) in declaration order: name -> size (n = links).
FIELDS: tuple[tuple[str, str], ...] = (
    ("q", "n"), ("dq", "n"), ("tau", "n"), ("x_d", "2"), ("K", "4"), ("D", "4"), ("D_null", "nn"),
    ("k_s", "1"), ("m_threshold", "1"), ("eps", "1"), ("lam", "1"), ("b", "n"), ("K_I", "nn"), ("dt", "1"),
)
CARTESIAN = ("complete_control", "complete_control_static", "cartesian_impedance")


class RecordingError(ValueError):
    """Bad input to the recorder; the message is one line: FILE: FIELD: PROBLEM."""

    def __init__(self, path, field: str, problem: str):
        super().__init__(f"{path}: {field}: {problem}")


def field_size(size: str, n: int) -> int:
    return {"n": n, "nn": n * n}.get(size) or int(size)


@dataclass(frozen=True)
class Recording:
    """The recorded sequence: float32 arrays, one row per step."""
    dof: int
    source: str
    arrays: dict[str, np.ndarray]      # name -> (steps, size) float32

    @property
    def steps(self) -> int:
        return self.arrays["q"].shape[0]


def read_trajectory(path: Path, n: int) -> dict[str, np.ndarray]:
    """t, q_meas, dq_meas and tau columns of a sim trajectory.csv (finite, t increasing)."""
    path = Path(path)
    try:
        fh = open(path, encoding="utf-8", newline="")
    except OSError as exc:
        raise RecordingError(path, "<file>", f"cannot read: {exc.strerror or exc}") from None
    with fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise RecordingError(path, "<file>", "empty file")
    header = [h.strip() for h in rows[0]]
    # The controller and the observer see the measured state; without noise it equals q, dq.
    wanted = {"t": ["t"]}
    for group, fallback in (("q_meas", "q"), ("dq_meas", "dq"), ("tau", "tau")):
        names = [f"{group}{i + 1}" for i in range(n)]
        if not all(name in header for name in names):
            names = [f"{fallback}{i + 1}" for i in range(n)]
        wanted[group] = names
    for names in wanted.values():
        for name in names:
            if name not in header:
                raise RecordingError(path, name, f"column missing (header has {', '.join(header[:12])}...)")
    if f"q{n + 1}" in header:
        raise RecordingError(path, f"q{n + 1}", f"the trajectory has more than the robot's {n} joints")
    data = rows[1:]
    if len(data) < 2:
        raise RecordingError(path, "<rows>", f"need at least 2 data rows, got {len(data)}")
    index = {name: header.index(name) for names in wanted.values() for name in names}
    out = {group: np.empty((len(data), len(names))) for group, names in wanted.items()}
    for r, row in enumerate(data):
        if len(row) != len(header):
            raise RecordingError(path, f"row {r + 2}", f"has {len(row)} fields, the header {len(header)}")
        for group, names in wanted.items():
            for c, name in enumerate(names):
                text = row[index[name]]
                try:
                    value = float(text)
                except ValueError:
                    raise RecordingError(path, f"row {r + 2}, column {name}", f"not a number: {text!r}") from None
                if not math.isfinite(value):
                    raise RecordingError(path, f"row {r + 2}, column {name}",
                                         f"non-finite value {text!r} (did the simulation diverge?)")
                out[group][r, c] = value
    t = out["t"][:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        raise RecordingError(path, f"row {bad[0] + 3}, column t", "time does not increase")
    return {"t": t, "q": out["q_meas"], "dq": out["dq_meas"], "tau": out["tau"]}


def scenario_gains(scenario_path: Path) -> tuple[int, dict[str, np.ndarray]]:
    """The link count and the constant targets and gains of a Cartesian scenario with an observer."""
    from sim.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario_path)
    except ScenarioError as exc:
        raise RecordingError(scenario_path, "<scenario>", str(exc)) from None
    c, n = sc.controller, sc.dof
    if c.type not in CARTESIAN:
        raise RecordingError(scenario_path, "controller.type",
                             f"the firmware runs complete_control, which needs a Cartesian scenario "
                             f"({', '.join(CARTESIAN)}), got {c.type!r}")
    if sc.observer_gain is None:
        raise RecordingError(scenario_path, "observer.K_I", "missing: the firmware runs the momentum observer")
    x_d = c.x_d
    if x_d is None:
        x_d = _fk_xy(sc.robot, c.q_d)
    # cartesian_impedance is complete_control with D_null = 0 and k_s = 0 (exactly).
    d_null = c.D_null if c.D_null is not None else np.zeros((n, n))
    gains = {"x_d": np.asarray(x_d, float), "K": np.asarray(c.K, float), "D": np.asarray(c.D, float),
             "D_null": np.asarray(d_null, float), "k_s": np.array(c.k_s), "m_threshold": np.array(c.m_threshold),
             "eps": np.array(c.eps), "lam": np.array(c.lam), "K_I": np.asarray(sc.observer_gain, float),
             "b": np.asarray(sc.joint_damping, float)}   # operational_space_control: the plant's friction
    return n, gains


def _fk_xy(robot, q_d) -> np.ndarray:
    """x_d = FK(q_d) from the derivation (Task 16 style targets)."""
    import sympy as sp

    from derive import derive_model

    model = derive_model(robot.dof)
    values = model.params.values(robot)
    fk = sp.lambdify(list(model.state.q), model.expr["fk"].xreplace(values)[:2, 0], "numpy")
    return np.asarray(fk(*q_d), float).reshape(2)


def build_recording(trajectory: dict[str, np.ndarray], n: int, gains: dict[str, np.ndarray],
                    max_steps: int, source: str) -> Recording:
    rows = trajectory["t"].size
    if max_steps < 2:
        raise ValueError(f"max_steps must be >= 2, got {max_steps}")
    # Every stride-th row and the last, so the recording spans the run: at most
    # ceil((rows - 1) / stride) + 1 <= max_steps rows.
    stride = max(1, math.ceil((rows - 1) / (max_steps - 1)))
    keep = np.arange(0, rows, stride)
    if keep[-1] != rows - 1:
        keep = np.append(keep, rows - 1)
    t = trajectory["t"][keep]
    dt = np.diff(t)
    dt = np.append(dt, dt[-1])
    steps = keep.size
    arrays: dict[str, np.ndarray] = {}
    for name, size in FIELDS:
        width = field_size(size, n)
        if name in ("q", "dq", "tau"):
            value = trajectory[name][keep]
        elif name == "dt":
            value = dt[:, None]
        else:
            value = np.broadcast_to(np.asarray(gains[name], float).reshape(1, width), (steps, width))
        value = np.asarray(value, float).reshape(steps, width)
        as_float = value.astype(np.float32)
        if not np.all(np.isfinite(as_float)):
            raise RecordingError(source, name, "does not fit in a float (overflow to inf)")
        arrays[name] = as_float
    return Recording(dof=n, source=f"{source} (every {stride} rows, {steps} steps)", arrays=arrays)


def _c_float(x: np.float32) -> str:
    """Exact C99 hex literal of a float, e.g. -0x1.921fb6p+0f."""
    v = float(x)
    if v == 0.0:
        return "-0.0f" if math.copysign(1.0, v) < 0 else "0.0f"
    mantissa, _, exponent = v.hex().partition("p")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}p{exponent}f"


def _c_field(values: np.ndarray, size: str) -> str:
    """One struct field's initializer: a scalar, or a {...} list for an array field."""
    text = ", ".join(_c_float(v) for v in values)
    return text if size == "1" else "{" + text + "}"


def render_c(rec: Recording) -> str:
    """recording.c from templates/firmware/recording.c.j2 (values printed here, layout there)."""
    rows = [[_c_field(rec.arrays[name][k], size) for name, size in FIELDS] for k in range(rec.steps)]
    return render("firmware/recording.c.j2", source=rec.source, source_c=_c_string(rec.source),
                  steps=rec.steps, rows=rows)


def _c_string(text: str) -> str:
    return "".join(ch if ch.isprintable() and ch not in '"\\' else "?" for ch in text)


def render_dof_header(rec: Recording) -> str:
    return render("firmware/fw_recording_dof.h.j2", dof=rec.dof)


def output_folder(out_dir, force: bool = False) -> OutputFolder:
    return OutputFolder(out_dir, "firmware-recording", tool="python -m firmware.record_inputs", force=force)


def write_recording(rec: Recording, out_dir: Path | OutputFolder) -> None:
    """All three files in one transaction: a failure leaves the folder as it was."""
    folder = out_dir if isinstance(out_dir, OutputFolder) else output_folder(out_dir)
    with folder.transaction() as tx:
        tx.write_text("recording.c", render_c(rec))
        tx.write_text("fw_recording_dof.h", render_dof_header(rec))
        with open(tx.path("recording.npz"), "wb") as fh:
            np.savez(fh, dof=np.array(rec.dof), source=np.array(rec.source), **rec.arrays)


def load_recording(path: Path) -> Recording:
    path = Path(path)
    try:
        with np.load(path) as data:
            arrays = {name: data[name] for name, _ in FIELDS}
            return Recording(dof=int(data["dof"]), source=str(data["source"]), arrays=arrays)
    except (OSError, KeyError, ValueError) as exc:
        raise RecordingError(path, "<file>", f"not a recording written by firmware.record_inputs: {exc}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m firmware.record_inputs", description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", required=True, type=Path, help="scenario YAML the trajectory was simulated from")
    ap.add_argument("--trajectory", required=True, type=Path, help="trajectory.csv written by python -m sim run")
    ap.add_argument("--out", required=True, type=Path, help="output directory")
    ap.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS, help="keep at most this many rows")
    ap.add_argument("--force", action="store_true",
                    help="write into a folder holding other files (they are never replaced or removed)")
    args = ap.parse_args(argv)
    if args.max_steps < 2:          # a recording spans the run: its first and last rows at least
        print(f"error: --max-steps: must be >= 2, got {args.max_steps}", file=sys.stderr)
        return 2
    try:
        folder = output_folder(args.out, args.force)     # checked before any work
        n, gains = scenario_gains(args.scenario)
        traj = read_trajectory(args.trajectory, n)
        rec = build_recording(traj, n, gains, args.max_steps, f"{args.scenario} via {args.trajectory}")
        write_recording(rec, folder)
    except (RecordingError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"recorded {rec.steps} steps of {rec.dof} links -> {args.out}/recording.c")
    return 0


if __name__ == "__main__":
    sys.exit(main())
