"""Property-based proof of the input rules: mutants of the valid robot and
scenario files (a key deleted, duplicated, retyped, a number perturbed or
replaced by an extreme, values nested, aliased, anchored, bombs, bytes
injected) are either refused with ONE line starting with the file's path, by
the project's error, or loaded as a valid object: a robot whose every value is
finite and in range in float, a scenario whose run succeeds (or is refused in
one line). Never another exception, never a second line.

Seeded (derandomize=True): the suite runs the same cases every time. The
normal suite runs PROFILE_EXAMPLES["default"] cases per file kind at parse
level; `make fuzz-inputs` sets HYPOTHESIS_PROFILE=long for many more.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.configuration import set_hypothesis_home_dir

from derive.robot import LINK_KEYS, RobotFileError, load_robot
from sim import native
from sim.run import simulate
from sim.scenario import DT_RANGE, MAX_ANGLE, MAX_STEPS, ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[1]
# Hypothesis caches what it learns (constants of the source) in .hypothesis/: keep the clone clean.
set_hypothesis_home_dir(os.path.join(tempfile.gettempdir(), "armgen-hypothesis"))
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "default")
PROFILE_EXAMPLES = {"default": {"parse": 220, "run": 60, "cli": 15}, "long": {"parse": 5000, "run": 600, "cli": 200}}[
    PROFILE
]


def _settings(kind: str):
    return settings(
        max_examples=PROFILE_EXAMPLES[kind],
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large],
    )


def _robot_bases() -> list[dict]:
    return [yaml.safe_load(p.read_text()) for p in sorted((ROOT / "robots").glob("*.yaml"))]


def _scenario_bases(duration: float | None = None) -> list[dict]:
    bases = []
    for path in sorted((ROOT / "sim" / "scenarios").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        data["robot"] = str((path.parent / data["robot"]).resolve())
        if duration is not None:  # short runs keep the end-to-end cases fast
            data["duration"] = duration
        bases.append(data)
    return bases


ROBOTS, SCENARIOS, SHORT_SCENARIOS = _robot_bases(), _scenario_bases(), _scenario_bases(duration=0.2)

# Numbers as text, written raw into the YAML: extremes, notations, YAML 1.1 look-alikes.
RAW_NUMBERS = [
    "1e400",
    "-1e400",
    "1e-400",
    "5e-324",
    "1e39",
    "1e-39",
    "1e10",
    "1e-10",
    "1" + "0" * 400,
    "1e99999999999",
    ".inf",
    "-.inf",
    ".nan",
    "0",
    "-0.0",
    "1e300",
    "-1e300",
    "2.5e-3",
    "-1",
    "1E+3",
    "5e4",
    "1e-3",
    "0x1F",
    "1_000",
    "1:30",
    "010",
    "+.5",
    "1.",
    '"1/3"',
    '"1/0"',
    '"2e-3/4"',
    "3",
    "1" * 5000,
    "1e9",
    "1e-9",
    "12345678901234567890.123456789",
]
RETYPED = [
    "text",
    "",
    True,
    False,
    None,
    [],
    {},
    [1, 2],
    {"a": 1},
    "x" * 5000,
    -7,
    0.5,
    [[1, 2], [3, 4]],
    "../nowhere.yaml",
    "\x00",
    "a\nb",
    {"design": "sqrt_damping", "zeta": 1},
]
FACTORS = [1e-12, 1e-3, 0.5, 0.999, 1.001, 2.0, 1e3, 1e12, -1.0, 0.0]
# Operations on the document, and then on its text; repeats weight the draw.
DATA_OPS = ["delete", "retype", "perturb", "perturb", "perturb", "raw", "raw", "nest", "alias", "recurse", "rename"]
TEXT_OPS = ["none", "none", "none", "dup_line", "drop_line", "bytes", "char", "truncate", "bomb"]
SPECIAL_CHARS = [":", "-", "[", "]", "{", "}", "&", "*", "!", "|", ">", "'", '"', "#", "%", "@", "`", "\t", ",", "?"]


def _positions(node, out=None, seen=None):
    """Every (container, key) below node: a place a mutation can act on (each container once)."""
    out, seen = ([] if out is None else out), (set() if seen is None else seen)
    if isinstance(node, (dict, list)) and id(node) not in seen:
        seen.add(id(node))
        for key in list(node) if isinstance(node, dict) else range(len(node)):
            out.append((node, key))
            _positions(node[key], out, seen)
    return out


@st.composite
def mutant(draw, bases, data_ops=None, text_ops=None) -> bytes:
    data_ops, text_ops = data_ops or DATA_OPS, text_ops or TEXT_OPS
    data = copy.deepcopy(draw(st.sampled_from(bases)))
    raw: dict[str, str] = {}
    for _ in range(draw(st.sampled_from([1, 1, 2, 3]))):
        places = _positions(data)
        if not places:
            break
        op = draw(st.sampled_from(data_ops))
        # Numbers a run uses (not the task number or the report's stated values).
        unused = {id(c) for c, _ in _positions(data.get("report"))} if isinstance(data, dict) else set()
        numbers = [
            (c, k)
            for c, k in places
            if isinstance(c[k], (int, float))
            and not isinstance(c[k], bool)
            and id(c) not in unused
            and not (c is data and k == "task")
        ]
        parent, key = draw(st.sampled_from(numbers if op == "perturb" and numbers else places))
        if op == "delete":
            del parent[key]
        elif op == "retype":
            parent[key] = copy.deepcopy(draw(st.sampled_from(RETYPED)))
        elif op == "perturb" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from(FACTORS))
        elif op in ("raw", "perturb"):
            token = f"RAWNUMBER{len(raw)}X"
            raw[token] = draw(st.sampled_from(RAW_NUMBERS))
            parent[key] = token
        elif op == "nest":
            value = parent[key]
            for _ in range(draw(st.integers(1, 40))):
                value = [value] if draw(st.booleans()) else {"k": value}
            parent[key] = value
        elif op == "alias":  # the same object twice: safe_dump writes an anchor and an alias
            other_parent, other_key = draw(st.sampled_from(places))
            other = other_parent.get(other_key) if isinstance(other_parent, dict) else other_parent[other_key]
            if not any(p is parent for p, _ in _positions(other)) and other is not parent:
                parent[key] = other
        elif op == "recurse":
            parent[key] = [1]
            parent[key].append(parent[key])
        elif op == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["colour", "Name", "links ", "dt_", "K_p", "q0", "name", "robot"]))] = (
                parent.pop(key)
            )
    try:
        text = yaml.safe_dump(
            data,
            default_flow_style=draw(st.sampled_from([False, None, True])),
            sort_keys=False,
            allow_unicode=True,
            width=draw(st.sampled_from([80, 10**6])),
        )
    except (RecursionError, yaml.YAMLError):
        text = "a: [1\n"
    for token, value in raw.items():
        text = text.replace(f"'{token}'", value).replace(token, value)
    blob = text.encode()
    for _ in range(draw(st.integers(0, 2))):
        op = draw(st.sampled_from(text_ops))
        lines = blob.split(b"\n")
        where = draw(st.integers(0, max(0, len(lines) - 1)))
        if op == "dup_line":
            lines.insert(where, lines[where])
        elif op == "drop_line" and len(lines) > 1:
            del lines[where]
        elif op == "bytes":
            at = draw(st.integers(0, len(blob)))
            blob = blob[:at] + draw(st.binary(min_size=1, max_size=6)) + blob[at:]
            continue
        elif op == "char":
            at = draw(st.integers(0, len(blob)))
            blob = blob[:at] + draw(st.sampled_from(SPECIAL_CHARS)).encode() + blob[at:]
            continue
        elif op == "truncate":
            blob = blob[: draw(st.integers(0, len(blob)))]
            continue
        elif op == "bomb":
            levels = draw(st.integers(2, 9))
            head = "".join(
                f"b{i}: &b{i} [{', '.join(['lol' if i == 0 else f'*b{i - 1}'] * 9)}]\n" for i in range(levels)
            )
            lines.insert(where, (head + f"bomb: *b{levels - 1}").encode())
        blob = b"\n".join(lines)
    return blob


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("mutants")


def _one_line_refusal(exc: Exception, path: Path) -> str:
    message = str(exc)
    assert "\n" not in message and "\r" not in message, f"message spans lines: {message[:400]!r}"
    assert message.startswith(f"{path}: "), f"message does not start with the path: {message[:400]!r}"
    assert len(message) < 3000, f"message of {len(message)} characters: {message[:200]!r}..."
    return message


def _assert_valid_robot(robot) -> None:
    """What an accepted robot must be: every value finite and in range in double and float."""
    tiny = np.finfo(np.float32).tiny
    values = [("gravity", robot.gravity)] + [
        (f"links[{i}].{k}", getattr(link, k)) for i, link in enumerate(robot.links) for k in LINK_KEYS
    ]
    for name, value in values:
        x = float(value)
        x32 = np.float32(x)
        assert math.isfinite(x) and np.isfinite(x32), f"{name} = {value} is not finite in double/float"
        assert (value == 0) == (x32 == 0), f"{name} = {value} changes to {x32} in float"
        assert value == 0 or (1e-9 <= abs(x) <= 1e9 and abs(x32) >= tiny), f"{name} = {value} out of range"
    for i, link in enumerate(robot.links):
        assert link.length > 0 and link.mass > 0 and 0 <= link.com <= link.length and link.inertia >= 0, link
        assert link.com > 0 or link.inertia > 0, f"links[{i}] is singular: {link}"
    assert len(robot.name) <= 64 and robot.name.isidentifier() and robot.dof >= 2, robot.name


def _assert_valid_scenario(sc) -> None:
    assert DT_RANGE[0] <= sc.dt <= DT_RANGE[1] and 1 <= sc.n_steps <= MAX_STEPS, (sc.dt, sc.n_steps)
    for name in ("q0", "dq0", "joint_damping"):
        value = getattr(sc, name)
        assert value.shape == (sc.dof,) and np.all(np.isfinite(value)), f"{name} = {value}"
    assert np.max(np.abs(sc.q0)) <= MAX_ANGLE


def _write(folder: Path, blob: bytes, name: str) -> Path:
    path = folder / name
    path.write_bytes(blob)
    return path


@_settings("parse")
@given(blob=mutant(ROBOTS))
def test_robot_mutant_is_refused_in_one_line_or_valid_in_float(folder, blob):
    path = _write(folder, blob, "robot.yaml")
    try:
        robot = load_robot(path)
    except RobotFileError as exc:
        _one_line_refusal(exc, path)
        return
    _assert_valid_robot(robot)


@_settings("parse")
@given(blob=mutant(SCENARIOS))
def test_scenario_mutant_is_refused_in_one_line_or_valid(folder, blob):
    path = _write(folder, blob, "scenario.yaml")
    try:
        sc = load_scenario(path)
    except ScenarioError as exc:
        _one_line_refusal(exc, path)
        return
    _assert_valid_scenario(sc)


@_settings("run")
@given(blob=mutant(SHORT_SCENARIOS, data_ops=["perturb"], text_ops=["none"]))
def test_accepted_scenario_mutant_runs_or_is_refused_in_one_line(folder, blob):
    """End to end through the simulator: loading and running either succeed with a
    finite trajectory or stop with one line (the pre-check or a diagnosed divergence)."""
    path = _write(folder, blob, "run.yaml")
    try:
        sc = load_scenario(path)
        if sc.n_steps > 20_000:  # valid, but too long for a fast suite
            return
        result = simulate(sc)
    except (ScenarioError, native.SimulationError) as exc:
        _one_line_refusal(exc, path)
        return
    assert np.all(np.isfinite(result.trajectory.q)) and np.all(np.isfinite(result.trajectory.tau))


def _cli(main, argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


@_settings("cli")
@given(robot_blob=mutant(ROBOTS), scenario_blob=mutant(SCENARIOS))
def test_failing_mutants_through_the_real_clis_exit_2_with_one_line_and_write_nothing(
    folder, robot_blob, scenario_blob
):
    """python -m derive --robot BAD --out DIR and python -m sim run BAD --out DIR, in process."""
    from derive.__main__ import main as derive_main
    from sim.__main__ import main as sim_main

    cases = [
        (derive_main, load_robot, RobotFileError, robot_blob, "cli_robot.yaml", "--robot"),
        (sim_main, load_scenario, ScenarioError, scenario_blob, "cli_scenario.yaml", "run"),
    ]
    for main, load, error, blob, name, command in cases:
        path = _write(folder, blob, name)
        try:
            load(path)
            continue  # accepted: a derivation would take seconds; the parse tests cover it
        except error as exc:
            expected = str(exc)
        out = folder / "out_never_written"
        status, stdout, stderr = _cli(main, [command, str(path), "--out", str(out)])
        assert status == 2, f"{name}: exit {status}, stderr {stderr[:300]!r}"
        assert stderr == f"error: {expected}\n", f"{name}: stderr {stderr[:400]!r}, expected one line {expected!r}"
        assert not out.exists(), f"{name}: {out} was created for a refused input"
