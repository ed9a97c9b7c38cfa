"""Recorded input sequence for the firmware, from a host simulation.

python -m firmware.record_inputs --api GEN/api/<robot>.json --scenario S.yaml --trajectory trajectory.csv
    --out DIR [--force]

Takes the states the controller saw (q_meas, dq_meas: state plus noise), the
applied torque and the time of each row of a simulated run, and the targets
and gains of its scenario, and keeps at most --max-steps rows spanning the
run: every stride-th row from the first, and the last.
Every value is rounded once to the nearest float here, so the target (float)
and the host reference (double) start from identical inputs and their
difference is the arithmetic alone. The observer step dt of a row is the
time to the next kept row (the last row repeats the previous interval).

What is recorded and called comes from the robot's manifest (api/<robot>.json):
every input name of a generated function that this run gives a value for
(`sources` below: the trajectory, the scenario's controller fields, the
observer gain, the plant's friction) is a field of struct fw_step, with the
manifest's size; the driver calls every stateless function whose inputs are
all recorded, then one controller step: the scenario's controller (from the
manifest's controller table) as its `_sc` entry, whose torque feeds the
observer's `_sc` step.

Writes, in one transaction (armgen/output.py: all three files or none; only
files of its manifest DIR/.armgen/firmware-recording.json are ever replaced):
    DIR/recording.c      const struct fw_step fw_recording[] (C99 hex floats; templates/firmware/)
    DIR/fw_manifest.h    the robot's C names, the fields, the calls and the controller step, as X-macros
    DIR/recording.npz    the same float32 arrays, the fields and the calls, for the host-side checks
Every problem is one line naming the file, the field and the problem.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armgen.output import OutputError, OutputFolder
from armgen.templates import render

DEFAULT_MAX_STEPS = 300
# Inputs the driver computes rather than records: the joint trig of the _sc entry points.
COMPUTED = ("sin_q", "cos_q")


class RecordingError(ValueError):
    """Bad input to the recorder; the message is one line: FILE: FIELD: PROBLEM."""

    def __init__(self, path, field: str, problem: str):
        super().__init__(f"{path}: {field}: {problem}")


class ScenarioInputError(RecordingError):
    """The scenario file's own refusal (its message already names the file and the field)."""

    def __init__(self, message: str):
        ValueError.__init__(self, message)


@dataclass(frozen=True)
class Field:
    """One member of struct fw_step: an input name of the manifest and its size."""

    name: str
    size: int
    scalar: bool


@dataclass(frozen=True)
class Recording:
    """The recorded sequence: float32 arrays, one row per step, and what the driver calls on it."""

    dof: int
    source: str
    arrays: dict[str, np.ndarray]  # field name -> (steps, size) float32, in struct order
    calls: tuple[str, ...] = ()  # stateless functions the driver calls every step, manifest order
    controller: str = ""  # the controller of the step (its _sc entry runs)
    scalars: tuple[str, ...] = ()  # fields passed by value (shape []), the rest are arrays

    @property
    def steps(self) -> int:
        return self.arrays["q"].shape[0]

    @property
    def fields(self) -> list[str]:
        return list(self.arrays)


# ------------------------------------------------------------------ manifest


def load_manifest(path: Path) -> dict:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RecordingError(path, "<file>", f"cannot read: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise RecordingError(path, "<file>", f"not JSON: {exc.msg} at line {exc.lineno}") from None
    for key in ("robot", "dof", "c", "functions", "controllers", "observer_state"):
        if key not in data:
            raise RecordingError(path, key, "missing: not an api/<robot>.json written by python -m derive")
    return data


def observer_functions(api: dict) -> tuple[dict, dict]:
    """(init, step): the stateful functions without and with the state as an input."""
    stateful = [f for f in api["functions"] if f["uses_state"]]
    init = [f for f in stateful if not any(a["in_state"] for a in f["inputs"])]
    step = [f for f in stateful if any(a["in_state"] for a in f["inputs"])]
    if len(init) != 1 or len(step) != 1:
        raise ValueError(
            f"manifest of {api['robot']}: expected one observer init and one step, got {[f['name'] for f in stateful]}"
        )
    return init[0], step[0]


def recorded_fields(api: dict, available: set[str], first: tuple[str, ...] = ()) -> tuple[Field, ...]:
    """Every input name of the manifest's functions the run gives a value for: the names in
    `first` (the controller step's inputs) in that order, then the rest in first-seen order."""
    seen: dict[str, Field] = {}
    for fn in api["functions"]:
        for arg in fn["inputs"]:
            if arg["in_state"] or arg["name"] in seen or arg["name"] not in available:
                continue
            seen[arg["name"]] = Field(arg["name"], int(arg["size"]), arg["shape"] == [])
    order = [name for name in first if name in seen] + [name for name in seen if name not in first]
    return tuple(seen[name] for name in order)


def called_functions(api: dict, fields) -> tuple[str, ...]:
    """The stateless functions whose every input is recorded (manifest order)."""
    names = {f.name if isinstance(f, Field) else f for f in fields}
    return tuple(
        fn["name"] for fn in api["functions"] if not fn["uses_state"] and all(a["name"] in names for a in fn["inputs"])
    )


# ------------------------------------------------------------ the run's values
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
                    raise RecordingError(
                        path, f"row {r + 2}, column {name}", f"non-finite value {text!r} (did the simulation diverge?)"
                    )
                out[group][r, c] = value
    t = out["t"][:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        raise RecordingError(path, f"row {bad[0] + 3}, column t", "time does not increase")
    return {"t": t, "q": out["q_meas"], "dq": out["dq_meas"], "tau": out["tau"]}


def scenario_values(
    scenario_path: Path, api: dict, generated: Path | None = None
) -> tuple[int, str, dict[str, np.ndarray]]:
    """The link count, the step's controller and every constant input value of a scenario
    with an observer: its controller's fields (by input name), K_I and the plant's friction b."""
    from sim.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario_path, generated)  # read against the manifest's own folder
    except ScenarioError as exc:  # already FILE: FIELD: PROBLEM
        raise ScenarioInputError(str(exc)) from None
    c, n = sc.controller, sc.dof
    if n != int(api["dof"]):
        raise RecordingError(scenario_path, "robot", f"has {n} links, the manifest's {api['robot']} {api['dof']}")
    table = {ctl["name"]: ctl for ctl in api["controllers"] if ctl["function"]}
    functions = {fn["name"]: fn for fn in api["functions"]}
    stepped = sorted(name for name, ctl in table.items() if functions[ctl["function"]].get("sincos"))
    if c.type not in table or c.type not in stepped:
        raise RecordingError(
            scenario_path,
            "controller.type",
            f"the firmware steps a controller with a _sc entry point ({', '.join(stepped)}), got {c.type!r}",
        )
    if sc.observer_gain is None:
        raise RecordingError(scenario_path, "observer.K_I", "missing: the firmware runs the momentum observer")
    values: dict[str, np.ndarray] = {}
    if sc.spatial:
        values = _resolved_values(sc, generated)
    else:
        for name in ("q_d", "x_d", "K_p", "K_d", "K", "D", "D_null", "k_s", "m_threshold", "eps", "lam"):
            value = getattr(c, name, None)
            if value is not None and not isinstance(value, (np.ndarray, float, int)):
                continue  # a design (e.g. a K_d damping ratio), not a value
            if value is not None:
                values[name] = np.asarray(value, float)
        if "x_d" not in values and "q_d" in values:
            values["x_d"] = _fk_xy(sc.robot, c.q_d)
    # no nullspace damping given: zero (cartesian_impedance is complete_control with D_null = 0, k_s = 0)
    values.setdefault("D_null", np.zeros((n, n)))
    values["K_I"] = np.asarray(sc.observer_gain, float)
    b = c.friction if c.friction is not None else sc.joint_damping
    values["b"] = np.asarray(b, float)  # operational_space_control: the plant's friction
    missing = [a for a in table[c.type]["inputs"] if a not in values and a not in TRAJECTORY]
    if missing:
        raise RecordingError(scenario_path, "controller", f"{c.type} needs {', '.join(missing)}, not given")
    return n, c.type, values


# Values of every row (from the trajectory; dt from the kept rows' times).
TRAJECTORY = ("q", "dq", "tau", "dt")
# A spatial arm's controller inputs, as the simulator resolved them (sim.gains.resolve): a joint
# target's tool pose x_d, R_d = FK(q_d) and K_d designs from the generated code the run used.
SPATIAL_INPUTS = ("q_d", "x_d", "R_d", "K_p", "K_d", "K", "D", "D_null", "k_s", "m_threshold", "eps", "lam")


def _resolved_values(sc, generated: Path | None) -> dict[str, np.ndarray]:
    """The controller's inputs of a spatial scenario, resolved as the simulator resolves them for its run
    (the same generated functions: the values the recorded loop ran with)."""
    from sim.gains import resolve
    from sim.model import generated_model
    from sim.scenario import ScenarioError

    try:
        gains = resolve(sc, generated_model(sc.robot, generated))
    except ScenarioError as exc:  # e.g. a K_d design that fails at q0: FILE: FIELD: PROBLEM already
        raise ScenarioInputError(str(exc)) from None
    values = {}
    for name in SPATIAL_INPUTS:
        value = getattr(gains, name)
        if value is not None:
            values[name] = np.asarray(value, float)
    return values


def _fk_xy(robot, q_d) -> np.ndarray:
    """x_d = FK(q_d) from the derivation (Task 16 style targets)."""
    import sympy as sp

    from derive import derive_model

    model = derive_model(robot.dof)
    values = model.params.values(robot)
    fk = sp.lambdify(list(model.state.q), model.expr["fk"].xreplace(values)[:2, 0], "numpy")
    return np.asarray(fk(*q_d), float).reshape(2)


def build_recording(
    trajectory: dict[str, np.ndarray],
    n: int,
    values: dict[str, np.ndarray],
    max_steps: int,
    source: str,
    fields=None,
    calls: tuple[str, ...] = (),
    controller: str = "",
) -> Recording:
    """fields: the struct's members (recorded_fields); None records the trajectory and every value given."""
    rows = trajectory["t"].size
    if max_steps < 2:
        raise ValueError(f"max_steps must be >= 2, got {max_steps}")
    if fields is None:
        fields = (
            [Field(name, n, False) for name in ("q", "dq", "tau")]
            + [Field("dt", 1, True)]
            + [Field(name, int(np.size(v)), np.ndim(v) == 0) for name, v in values.items()]
        )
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
    for f in fields:
        if f.name in ("q", "dq", "tau"):
            value = trajectory[f.name][keep]
        elif f.name == "dt":
            value = dt[:, None]
        else:
            given = np.asarray(values[f.name], float)
            if given.size != f.size:
                raise RecordingError(source, f.name, f"has {given.size} values, the function takes {f.size}")
            value = np.broadcast_to(given.reshape(1, f.size), (steps, f.size))
        value = np.asarray(value, float).reshape(steps, f.size)
        as_float = value.astype(np.float32)
        if not np.all(np.isfinite(as_float)):
            raise RecordingError(source, f.name, "does not fit in a float (overflow to inf)")
        arrays[f.name] = as_float
    return Recording(
        dof=n,
        source=f"{source} (every {stride} rows, {steps} steps)",
        arrays=arrays,
        calls=tuple(calls),
        controller=controller,
        scalars=tuple(f.name for f in fields if f.scalar),
    )


def record(
    api: dict,
    trajectory: dict[str, np.ndarray],
    n: int,
    controller: str,
    values: dict[str, np.ndarray],
    max_steps: int,
    source: str,
) -> Recording:
    """The manifest's view of a run: the fields it has inputs for, the functions they feed."""
    init, step = observer_functions(api)
    ctl = next(c for c in api["controllers"] if c["name"] == controller)
    step_inputs = [*ctl["inputs"], *(a["name"] for a in step["inputs"] if not a["in_state"])]
    fields = recorded_fields(api, set(TRAJECTORY) | set(values), tuple(dict.fromkeys(step_inputs)))
    names = {f.name for f in fields}
    for need in [a["name"] for a in step["inputs"] + init["inputs"] if not a["in_state"]] + list(ctl["inputs"]):
        if need not in names:
            raise RecordingError(source, need, "the controller step needs it and the run gives no value")
    return build_recording(trajectory, n, values, max_steps, source, fields, called_functions(api, fields), controller)


def _c_float(x: np.float32) -> str:
    """Exact C99 hex literal of a float, e.g. -0x1.921fb6p+0f."""
    v = float(x)
    if v == 0.0:
        return "-0.0f" if math.copysign(1.0, v) < 0 else "0.0f"
    mantissa, _, exponent = v.hex().partition("p")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}p{exponent}f"


def _c_field(values: np.ndarray, scalar: bool) -> str:
    """One struct field's initializer: a scalar, or a {...} list for an array field."""
    text = ", ".join(_c_float(v) for v in values)
    return text if scalar else "{" + text + "}"


def render_c(rec: Recording) -> str:
    """recording.c from templates/firmware/recording.c.j2 (values printed here, layout there)."""
    rows = [[_c_field(rec.arrays[name][k], name in rec.scalars) for name in rec.arrays] for k in range(rec.steps)]
    return render(
        "firmware/recording.c.j2", source=rec.source, source_c=_c_string(rec.source), steps=rec.steps, rows=rows
    )


def _c_string(text: str) -> str:
    return "".join(ch if ch.isprintable() and ch not in '"\\' else "?" for ch in text)


def _c_args(fn: dict, *, sincos: bool, outputs: list[str], inputs: dict[str, str] | None = None) -> str:
    """A call's argument list in the driver's names: FW_IN(x) for a recorded x, FW_P, then outputs."""
    inputs = inputs or {}
    args = ["FW_SIN_Q", "FW_COS_Q"] if sincos else []
    args += [inputs.get(a["name"], f"FW_IN({a['name']})") for a in fn["inputs"] if not a["in_state"]]
    return ", ".join(args + ["FW_P"] + outputs)


def manifest_header_context(api: dict, rec: Recording) -> dict:
    """The printed X-macro entries of fw_manifest.h (templates/firmware/fw_manifest.h.j2)."""
    fns = {fn["name"]: fn for fn in api["functions"]}
    calls = []
    for name in rec.calls:
        fn, offset, outs = fns[name], 0, []
        for out in fn["outputs"]:
            outs.append(f"FW_OUT({offset})")
            offset += int(out["size"])
        calls.append({"name": name, "count": offset, "args": _c_args(fn, sincos=False, outputs=outs)})
    init, step = observer_functions(api)
    ctl_fn = fns[next(c for c in api["controllers"] if c["name"] == rec.controller)["function"]]
    (torque,) = ctl_fn["outputs"]
    c = api["c"]
    prefix = c["params_default"][: -len("_params_default")]
    return {
        "robot": api["robot"],
        "prefix": prefix,
        "c": c,
        "header": Path(api["files"]["c_header"]).name,
        "dof": rec.dof,
        "source": api.get("source", ""),
        "fields": [
            f"S({name})" if name in rec.scalars else f"A({name}, {rec.arrays[name].shape[1]})" for name in rec.arrays
        ],
        "calls": calls,
        "controller": rec.controller + "_sc",
        "controller_count": int(torque["size"]),
        "controller_args": _c_args(ctl_fn, sincos=True, outputs=["FW_TAU"]),
        "observer_init": init["name"],
        "observer_init_args": _c_args(init, sincos=False, outputs=["FW_STATE"]),
        "observer_step": step["name"] + "_sc",
        # the observer sees the torque the controller just commanded
        "observer_step_args": _c_args(step, sincos=True, outputs=["FW_STATE"], inputs={torque["name"]: "FW_TAU"}),
        "state": [{"name": s["name"], "count": int(s["count"])} for s in api["observer_state"]],
    }


def render_manifest_header(api: dict, rec: Recording) -> str:
    return render("firmware/fw_manifest.h.j2", **manifest_header_context(api, rec))


def output_folder(out_dir, force: bool = False) -> OutputFolder:
    return OutputFolder(out_dir, "firmware-recording", tool="python -m firmware.record_inputs", force=force)


def write_recording(rec: Recording, out_dir: Path | OutputFolder, api: dict) -> None:
    """All three files in one transaction: a failure leaves the folder as it was."""
    folder = out_dir if isinstance(out_dir, OutputFolder) else output_folder(out_dir)
    header = render_manifest_header(api, rec)
    with folder.transaction() as tx:
        tx.write_text("recording.c", render_c(rec))
        tx.write_text("fw_manifest.h", header)
        with open(tx.path("recording.npz"), "wb") as fh:
            np.savez(
                fh,
                dof=np.array(rec.dof),
                source=np.array(rec.source),
                fields=np.array(rec.fields),
                calls=np.array(rec.calls, dtype=str),
                controller=np.array(rec.controller),
                scalars=np.array(rec.scalars, dtype=str),
                **{f"field_{name}": value for name, value in rec.arrays.items()},
            )


def load_recording(path: Path) -> Recording:
    path = Path(path)
    try:
        with np.load(path) as data:
            arrays = {str(name): data[f"field_{name}"] for name in data["fields"]}
            return Recording(
                dof=int(data["dof"]),
                source=str(data["source"]),
                arrays=arrays,
                calls=tuple(str(x) for x in data["calls"]),
                controller=str(data["controller"]),
                scalars=tuple(str(x) for x in data["scalars"]),
            )
    except (OSError, KeyError, ValueError) as exc:
        raise RecordingError(path, "<file>", f"not a recording written by firmware.record_inputs: {exc}") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m firmware.record_inputs", description=__doc__.splitlines()[0])
    ap.add_argument(
        "--api",
        required=True,
        type=Path,
        help="the robot's manifest, api/<robot>.json of the folder python -m derive wrote",
    )
    ap.add_argument("--scenario", required=True, type=Path, help="scenario YAML the trajectory was simulated from")
    ap.add_argument("--trajectory", required=True, type=Path, help="trajectory.csv written by python -m sim run")
    ap.add_argument("--out", required=True, type=Path, help="output directory")
    ap.add_argument("--max-steps", type=int, default=DEFAULT_MAX_STEPS, help="keep at most this many rows")
    ap.add_argument(
        "--force",
        action="store_true",
        help="write into a folder holding other files (they are never replaced or removed)",
    )
    args = ap.parse_args(argv)
    if args.max_steps < 2:  # a recording spans the run: its first and last rows at least
        print(f"error: --max-steps: must be >= 2, got {args.max_steps}", file=sys.stderr)
        return 2
    try:
        folder = output_folder(args.out, args.force)  # checked before any work
        api = load_manifest(args.api)
        n, controller, values = scenario_values(args.scenario, api, args.api.resolve().parent.parent)
        traj = read_trajectory(args.trajectory, n)
        rec = record(api, traj, n, controller, values, args.max_steps, f"{args.scenario} via {args.trajectory}")
        write_recording(rec, folder, api)
    except (RecordingError, OutputError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(
        f"recorded {rec.steps} steps of {rec.dof} links, {len(rec.fields)} inputs for {len(rec.calls)} functions "
        f"and the {rec.controller} step -> {args.out}/recording.c"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
