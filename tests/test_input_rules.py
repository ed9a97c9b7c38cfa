"""The input rules of docs/input_rules.md, one reproducer each: every bad robot
or scenario file is refused with one line naming the file, the field and the
problem, quickly and in bounded memory; every number a person writes is read
as that number; the sampled damping limit that refuses a scenario before its
run is where the loop really turns unstable; a run that still diverges says
what diverged first and why."""

from __future__ import annotations

import os
import re
import time
import tracemalloc
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive.robot import DEPENDENCY_MODULES, IMPORTED_MODULES, PROJECT_PACKAGES, RobotFileError, load_robot
from sim import native
from sim.gains import check_sampled_limits, damping_terms, resolve
from sim.model import generated_model
from sim.noise import measurement_noise
from sim.run import loop_config, simulate
from sim.scenario import ScenarioError, load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
ARM3 = ROOT / "robots" / "planar3.yaml"
LINK = "{length: 0.5, mass: 2, com: 0.25, inertia: 0.04, damping: 0.5}"
ROBOT = f"name: arm2\ngravity: 9.81\nlinks:\n  - {LINK}\n  - {LINK}\n"
SCENARIO = (
    f"robot: {ARM3}\nduration: 1.0\ndt: 0.001\nq0_deg: [90, -45, 35]\n"
    "controller: {type: cartesian_impedance, x_d: [-0.5, 0.5], K: 40, D: 50}\n"
    "wall: {point: [-0.2, 0.0], normal: [1.0, 0.0], stiffness: 50000.0, damping: 300.0}\n"
)
# The classic "billion laughs": 9 levels of 9 aliases, 10^9 strings from a few hundred bytes.
LAUGHS = "".join(
    f"{c}: &{c} [{','.join([repr('lol') if c == 'a' else '*' + chr(ord(c) - 1)] * 9)}]\n" for c in "abcdefghi"
)
LOADERS = {"robot": (load_robot, RobotFileError), "scenario": (load_scenario, ScenarioError)}


def _refused(path, load, error, field: str, *words) -> str:
    """The one-line message of refusing `path`, checked to name path and field and to hold `words`."""
    with pytest.raises(error) as info:
        load(path)
    message = str(info.value)
    assert "\n" not in message and len(message) < 1000, f"not one short line ({len(message)} chars): {message[:300]!r}"
    assert message.startswith(f"{path}: {field}: "), f"expected '{path}: {field}: ...', got {message!r}"
    for word in words:
        assert word in message, f"expected {word!r} in {message!r}"
    return message


def _write(tmp_path, content, name="input.yaml") -> Path:
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


# --- the shared loader: both file kinds --------------------------------------------

SHARED = [
    # (id, content from the valid file's text, field, words of the problem)
    ("billion_laughs", lambda v: LAUGHS + v, "e[0]", "expands to more than"),
    (
        "deep_flow_nesting",
        lambda v: v + "extra: " + "[" * 5000 + "]" * 5000 + "\n",
        "extra" + "[0]" * 31,
        "nested deeper than 32",
    ),
    (
        "deep_block_nesting",
        lambda v: v + "extra:\n" + "".join(" " * i + "- \n" for i in range(1, 60)),
        "extra" + "[0]" * 31,
        "nested deeper than 32",
    ),
    ("duplicate_top_key", lambda v: v + v.splitlines()[1] + "\n", None, "duplicate key"),
    ("binary_garbage", lambda v: bytes(range(256)) * 4, "<file>", "UTF-8"),
    ("nul_byte", lambda v: v.encode()[:10] + b"\x00" + v.encode()[10:], "<file>", "control character U+0000"),
    ("escape_byte", lambda v: v.encode() + b"# \x1b[31m\n", "<file>", "control character U+001B"),
    ("latin1_text", lambda v: v.encode() + "# caf\u00e9\n".encode("latin-1"), "<file>", "not UTF-8"),
    ("two_documents", lambda v: v + "---\n" + v, "<file>", "more than one YAML document"),
    ("unsupported_tag", lambda v: v + "extra: !!binary aGk=\n", "extra", "tag !!binary is not supported"),
    ("python_tag", lambda v: v + "extra: !!python/object:os.system {}\n", "extra", "is not supported"),
    ("recursive_alias", lambda v: v + "extra: &x [*x]\n", "extra[0]", "recursive"),
    ("undefined_alias", lambda v: v + "extra: *nowhere\n", "extra", "no anchor"),
    ("list_as_key", lambda v: v + "? [1, 2]\n: 3\n", "<file>", "mapping key must be a single value"),
    ("syntax_error", lambda v: v + "extra: [1, 2\n", "<file>", "invalid YAML at line"),
    ("over_one_mib", lambda v: v + "# " + "x" * (1 << 20) + "\n", "<file>", "larger than the limit"),
]


@pytest.mark.parametrize("kind", LOADERS)
@pytest.mark.parametrize("case_id, mutate, field, problem", SHARED, ids=[c[0] for c in SHARED])
def test_bad_file_is_one_line_naming_file_and_field_fast_and_small(tmp_path, kind, case_id, mutate, field, problem):
    """Each loader rule refuses its reproducer in both file kinds within 1 s and 20 MB."""
    valid = ROBOT if kind == "robot" else SCENARIO
    path = _write(tmp_path, mutate(valid))
    field = field or valid.splitlines()[1].split(":")[0]
    t0 = time.perf_counter()
    _refused(path, *LOADERS[kind], field, problem)
    elapsed = time.perf_counter() - t0
    tracemalloc.start()
    try:
        _refused(path, *LOADERS[kind], field, problem)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert elapsed < 1.0 and peak < 20e6, f"{case_id}: took {elapsed:.2f} s and {peak / 1e6:.1f} MB"


def test_alias_bomb_in_a_value_that_a_message_would_print_is_refused_before_expanding(tmp_path):
    """The issue's case: the expansion lands in `name`, which an error message printed whole."""
    path = _write(
        tmp_path, "".join(LAUGHS.splitlines(keepends=True)[:4]) + "name: [*d, *d]\ngravity: 9.81\nlinks: []\n"
    )
    _refused(path, load_robot, RobotFileError, "name[0]", "billion laughs")


@pytest.mark.parametrize("kind", LOADERS)
def test_nested_duplicate_key_is_refused_naming_its_full_field(tmp_path, kind):
    text = (
        ROBOT.replace("mass: 2,", "mass: 2, mass: 3,", 1)
        if kind == "robot"
        else SCENARIO.replace("K: 40,", "K: 40, K: 41,")
    )
    field = "links[0].mass" if kind == "robot" else "controller.K"
    _refused(_write(tmp_path, text), *LOADERS[kind], field, "duplicate key", "line 4" if kind == "robot" else "line 5")


@pytest.mark.parametrize("kind", LOADERS)
def test_paths_that_are_not_readable_files_are_one_line_each(tmp_path, kind):
    """Missing, a directory, below a regular file, a dangling link, a FIFO (reading it would hang)."""
    load, error = LOADERS[kind]
    (tmp_path / "file").write_text("x")
    (tmp_path / "dangling").symlink_to(tmp_path / "gone")
    os.mkfifo(tmp_path / "fifo")
    cases = {
        tmp_path / "absent.yaml": "No such file",
        tmp_path: "is a directory",
        tmp_path / "file" / "x.yaml": "Not a directory",
        tmp_path / "dangling": "No such file",
        tmp_path / "fifo": "not a regular file",
    }
    for path, words in cases.items():
        _refused(path, load, error, "<file>", words)


@pytest.mark.parametrize("kind", LOADERS)
def test_huge_string_value_is_printed_truncated(tmp_path, kind):
    """A 100 000-character value in a field whose message shows it: the line stays short."""
    text = (
        ROBOT.replace("name: arm2", "name: " + "a" * 100_000)
        if kind == "robot"
        else SCENARIO.replace("type: cartesian_impedance", "type: " + "a" * 100_000)
    )
    message = _refused(
        _write(tmp_path, text), *LOADERS[kind], "name" if kind == "robot" else "controller.type", "100000 characters"
    )
    # the value is cut to about 60 characters; the rest of the line names the field and what it expects
    # (a scenario lists the robot's controllers, which grows with the spec)
    assert "a" * 80 not in message and len(message) < 1000, f"message is {len(message)} characters"


def test_numbers_as_people_write_them_are_numbers_in_both_kinds(tmp_path):
    """1e-3, 5e4 and 1E+3 (strings to PyYAML's YAML 1.1) are numbers in robot and scenario files."""
    robot = load_robot(
        _write(
            tmp_path,
            ROBOT.replace("damping: 0.5", "damping: 1e-3", 1)
            .replace("mass: 2", "mass: 5e0", 1)
            .replace("gravity: 9.81", "gravity: 1E+1"),
            "r.yaml",
        )
    )
    assert (robot.links[0].damping, robot.links[0].mass, robot.gravity) == (sp.Rational(1, 1000), 5, 10)
    sc = load_scenario(
        _write(
            tmp_path,
            SCENARIO.replace("dt: 0.001", "dt: 1e-3").replace("stiffness: 50000.0", "stiffness: 5e4"),
            "s.yaml",
        )
    )
    assert (sc.dt, sc.wall.stiffness, sc.n_steps) == (1e-3, 5e4, 1000), (sc.dt, sc.wall.stiffness, sc.n_steps)


def test_yaml_1_1_surprises_are_text_not_numbers_or_booleans(tmp_path):
    """Under YAML 1.2 rules 010 is ten (not octal 8), and 1:30 / yes are text (not 90 / True)."""
    robot = load_robot(_write(tmp_path, ROBOT.replace("mass: 2", "mass: 010", 1), "r.yaml"))
    assert robot.links[0].mass == 10, robot.links[0].mass
    _refused(
        _write(tmp_path, ROBOT.replace("mass: 2", "mass: 1:30", 1)),
        load_robot,
        RobotFileError,
        "links[0].mass",
        "expected a number",
        "'1:30'",
    )
    _refused(
        _write(tmp_path, ROBOT.replace("mass: 2", "mass: yes", 1)),
        load_robot,
        RobotFileError,
        "links[0].mass",
        "expected a number",
        "'yes'",
    )


# --- robot files: values as the targets hold them -------------------------------------


def _link_file(**fields) -> str:
    values = dict(length="0.5", mass="2", com="0.25", inertia="0.04", damping="0.5")
    values.update(fields)
    link = "{" + ", ".join(f"{k}: {v}" for k, v in values.items()) + "}"
    return f"name: arm2\ngravity: 9.81\nlinks:\n  - {LINK}\n  - {link}\n"


VALUES = [
    # (id, field values, field, words): each value passes the old rules and broke a target.
    ("1e400_not_finite", {"mass": "1e400"}, "links[1].mass", "not finite in double"),
    ("400_digit_integer", {"mass": "1" + "0" * 400}, "links[1].mass", "not finite in double"),
    ("5000_digit_integer", {"mass": "1" * 5000}, "links[1].mass", "5000 significant digits"),
    ("1e-400_underflows_to_zero", {"inertia": "1e-400"}, "links[1].inertia", "underflows to 0"),
    ("1e39_overflows_float", {"length": "1e39", "com": "1"}, "links[1].length", "overflows the float build"),
    ("1e-39_not_normal_float", {"inertia": "1e-39"}, "links[1].inertia", "not a normal float"),
    ("1e10_beyond_range", {"mass": "1e10"}, "links[1].mass", "[1e-9, 1e9]"),
    ("1e-10_below_range", {"damping": '"1/1e10"'}, "links[1].damping", "[1e-9, 1e9]"),
    ("inf", {"mass": ".inf"}, "links[1].mass", "must be finite"),
    ("huge_exponent", {"mass": "1e99999999999"}, "links[1].mass", "not finite"),
    ("many_digits", {"mass": "1." + "1" * 2000}, "links[1].mass", "significant digits"),
    ("last_link_singular", {"com": "0", "inertia": "0"}, "links[1]", "singular at every configuration"),
]


@pytest.mark.parametrize("fields, field, words", [c[1:] for c in VALUES], ids=[c[0] for c in VALUES])
def test_robot_value_that_a_target_cannot_hold_is_refused(tmp_path, fields, field, words):
    _refused(_write(tmp_path, _link_file(**fields)), load_robot, RobotFileError, field, words)


def test_range_limits_themselves_are_accepted_exactly(tmp_path):
    """1e-9 and 1e9 are inside the rule, and 0 stays allowed where the field allows it."""
    robot = load_robot(_write(tmp_path, _link_file(mass="1e9", inertia="1e-9", damping="0")))
    link = robot.links[1]
    assert (link.mass, link.inertia, link.damping) == (10**9, sp.Rational(1, 10**9), 0)
    for value in (link.mass, link.inertia):
        assert np.isfinite(np.float32(float(value))) and np.float32(float(value)) != 0


def test_decimals_are_exact_from_their_text_not_rounded_through_double(tmp_path):
    """0.1 is 1/10 and a 20-digit decimal keeps all its digits (a double keeps about 17)."""
    text = "0.12345678901234567891"
    robot = load_robot(_write(tmp_path, _link_file(length="0.5", com=text)))
    got = robot.links[1].com
    assert got == sp.Rational(12345678901234567891, 10**20), f"{text} became {got}"
    assert got != sp.Rational(Fraction(float(text))), "the value went through a double"
    assert load_robot(_write(tmp_path, _link_file(damping="0.1"))).links[1].damping == sp.Rational(1, 10)


def _mass_matrix(lengths, masses, coms, inertias, q) -> np.ndarray:
    """M(q) of a planar chain, independently of the derivation: sum over links of
    m Jv^T Jv + I Jw^T Jw, with the Jacobians built from the joint positions."""
    n = len(lengths)
    angles = np.cumsum(q)
    joints = np.vstack([[0.0, 0.0], np.cumsum(np.c_[np.cos(angles), np.sin(angles)] * np.array(lengths)[:, None], 0)])
    m = np.zeros((n, n))
    for k in range(n):
        com = joints[k] + coms[k] * np.array([np.cos(angles[k]), np.sin(angles[k])])
        jv = np.zeros((2, n))
        for j in range(k + 1):
            r = com - joints[j]
            jv[:, j] = [-r[1], r[0]]  # z x r
        jw = np.array([[1.0] * (k + 1) + [0.0] * (n - k - 1)])
        m += masses[k] * jv.T @ jv + inertias[k] * jw.T @ jw
    return m


def _conditioning(m) -> float:
    w = np.linalg.eigvalsh(m)
    return w[0] / w[-1]


def test_zero_com_and_inertia_on_the_last_link_makes_M_singular_everywhere():
    """The claim of the last-link message, from an independent M: singular at 200 random q."""
    rng = np.random.default_rng(7)
    for q in rng.uniform(-np.pi, np.pi, (200, 3)):
        ratio = _conditioning(_mass_matrix([0.3, 0.3, 0.3], [3, 3, 3], [0.15, 0.15, 0.0], [0.02, 0.02, 0.0], q))
        assert abs(ratio) < 1e-14, f"M is regular at q={q} (lambda_min / lambda_max = {ratio:.3g})"


def test_zero_com_and_inertia_on_a_middle_link_makes_M_singular_only_somewhere():
    """The claim of the other message: with point-mass links beyond it, M is singular with
    the arm stretched and regular when bent; with inertia beyond it, regular at both."""
    point_masses = dict(lengths=[0.3, 0.3, 0.3], masses=[3, 3, 3], coms=[0.15, 0.0, 0.3], inertias=[0.02, 0.0, 0.0])
    stretched, bent = np.zeros(3), np.array([0.3, 1.1, -0.7])
    assert abs(_conditioning(_mass_matrix(**point_masses, q=stretched))) < 1e-14
    assert _conditioning(_mass_matrix(**point_masses, q=bent)) > 1e-4
    with_inertia = dict(point_masses, inertias=[0.02, 0.0, 0.01])
    for q in (stretched, bent):
        assert _conditioning(_mass_matrix(**with_inertia, q=q)) > 1e-4, f"M singular at {q}"


def test_the_independent_mass_matrix_is_the_derived_one():
    """The oracle above is M of the generated code at the report's arm (so its verdicts count)."""
    from sim_helpers import numpy_module

    arm3 = numpy_module()
    q = np.array([0.4, -1.2, 2.0])
    third = 1 / 3
    mine = _mass_matrix([third] * 3, [3.0] * 3, [third / 2] * 3, [1 / 36] * 3, q)
    assert np.allclose(mine, arm3.mass_matrix(q), rtol=1e-13, atol=1e-15), f"{mine} vs {arm3.mass_matrix(q)}"


def test_middle_link_singular_message_says_can_not_always(tmp_path):
    text = _link_file().replace(f"  - {LINK}\n", "  - {length: 0.5, mass: 2, com: 0, inertia: 0, damping: 0.5}\n", 1)
    message = _refused(_write(tmp_path, text), load_robot, RobotFileError, "links[0]", "joint 1")
    assert "every configuration" not in message and "singular where" in message, message


NAMES = [
    ("over_64_characters", "a" * 65, "longer than 64"),
    ("stdlib_math", "math", "standard-library"),
    ("stdlib_os", "os", "standard-library"),
    ("numpy", "numpy", "the generated code imports"),
    ("casadi", "casadi", "the generated code imports"),
    ("cffi", "cffi", "the generated code imports"),
    ("dependency_sympy", "sympy", "depends on"),
    ("project_sim", "sim", "this project's packages"),
    ("project_derive", "derive", "this project's packages"),
    ("project_tests", "tests", "this project's"),
]


@pytest.mark.parametrize("name, words", [c[1:] for c in NAMES], ids=[c[0] for c in NAMES])
def test_names_that_would_shadow_a_module_or_are_too_long_are_refused(tmp_path, name, words):
    _refused(_write(tmp_path, ROBOT.replace("name: arm2", f"name: {name}")), load_robot, RobotFileError, "name", words)


def test_module_lists_cover_every_import_of_the_generated_code():
    """Independent of the list in derive/robot.py: every module the Python and CasADi
    templates import is a standard-library module or listed as imported."""
    imported = set()
    for template in (ROOT / "templates").glob("[pc]*/*.j2"):
        imported |= set(re.findall(r"^\s*(?:import|from)\s+([A-Za-z_]\w*)", template.read_text(), re.M))
    import sys

    missing = {m for m in imported if m not in sys.stdlib_module_names and m not in IMPORTED_MODULES}
    assert imported and not missing, f"templates import {sorted(missing)}, not refused as names"
    assert {"derive", "sim", "firmware", "armgen", "tests", "benchmarks"} <= PROJECT_PACKAGES
    assert not (IMPORTED_MODULES & DEPENDENCY_MODULES)


# --- scenario files ---------------------------------------------------------------------

SCENARIO_VALUES = [
    ("dt_subnormal", ("dt: 0.001", "dt: 5e-324"), "dt", "must lie in [1e-09, 1] s"),
    ("duration_huge_integer", ("duration: 1.0", "duration: 1" + "0" * 400), "duration", "finite in double"),
    ("duration_5000_digits", ("duration: 1.0", "duration: " + "9" * 5000), "duration", "must be finite"),
    ("duration_huge_float", ("duration: 1.0", "duration: 1e300"), "duration", "more than the limit"),
    ("q0_1e300", ("q0_deg: [90, -45, 35]", "q0: [1e300, 0, 0]"), "q0[0]", "1000 rad"),
    ("q0_deg_beyond", ("q0_deg: [90, -45, 35]", "q0_deg: [90, 1e6, 35]"), "q0_deg[1]", "1000 rad"),
    ("dq0_huge", ("dt: 0.001", "dt: 0.001\ndq0: [0, 0, 1e5]"), "dq0[2]", "1000 rad/s"),
    (
        "noise_sample_time_huge",
        ("dt: 0.001", "dt: 0.001\nnoise: {seed: 1, q: {power: 1e-4, sample_time: 1e300}}"),
        "noise.q.sample_time",
        "more than the limit",
    ),
    (
        "noise_std_huge",
        ("dt: 0.001", "dt: 0.001\nnoise: {seed: 1, q: {power: 1e10, sample_time: 0.01}}"),
        "noise.q.power",
        "standard deviation",
    ),
    ("gain_beyond_1e150", ("K: 40,", "K: 1e200,"), "controller.K", "beyond 1e150"),
    ("robot_path_with_nul", (f"robot: {ARM3}", 'robot: "a\\0b"'), "robot", "NUL"),
    ("robot_path_too_long", (f"robot: {ARM3}", "robot: " + "a" * 5000), "robot", "longer than 4096"),
    ("controller_type_a_list", ("type: cartesian_impedance", "type: [1, 2]"), "controller.type", "expected one of"),
]


@pytest.mark.parametrize("edit, field, words", [c[1:] for c in SCENARIO_VALUES], ids=[c[0] for c in SCENARIO_VALUES])
def test_scenario_value_out_of_bounds_is_one_line_not_an_exception(tmp_path, edit, field, words):
    assert edit[0] in SCENARIO, edit
    _refused(_write(tmp_path, SCENARIO.replace(edit[0], edit[1], 1)), load_scenario, ScenarioError, field, words)


def test_damping_design_that_cannot_be_built_is_one_line(tmp_path):
    """symmetric_damping needs a positive definite K_p; a singular one is refused naming the design."""
    text = SCENARIO.replace(
        "controller: {type: cartesian_impedance, x_d: [-0.5, 0.5], K: 40, D: 50}",
        "controller: {type: joint_pd, q_d_deg: [0, 0, 0], K_p: [0, 1, 1], K_d: {design: symmetric_damping, zeta: 1}}",
    )
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError, match=re.escape(f"{path}: controller.K_d.design: symmetric_damping cannot")):
        simulate(load_scenario(path))


# --- the sampled damping limit ------------------------------------------------------------

FREE = {
    "robot": str(ARM3),
    "duration": 0.03,
    "dt": 0.001,
    "q0_deg": [30, 40, 50],
    "dq0": [0.1, -0.2, 0.3],
    "joint_damping": [0, 0, 0],
}
DAMPED = [
    ("K_d", {"type": "joint_pd", "q_d_deg": [30, 40, 50], "K_p": 0, "K_d": 5000}, "M^-1 K_d"),
    ("D", {"type": "cartesian_impedance", "q_d_deg": [30, 40, 50], "K": 0, "D": 5000}, "M^-1 J^T D J"),
    ("D_null", {"type": "complete_control", "q_d_deg": [30, 40, 50], "K": 0, "D": 0, "D_null": 5000}, "N D_null"),
    (
        "D_null",
        {"type": "complete_control_static", "q_d_deg": [30, 40, 50], "K": 0, "D": 0, "D_null": 5000},
        "N D_null",
    ),
    (
        "D",
        {"type": "operational_space_control", "q_d_deg": [30, 40, 50], "K": 0, "D": 5000, "D_null": 0},
        "J^T Lambda D J",
    ),
]


def _refusal(data) -> str:
    with pytest.raises(ScenarioError) as info:
        simulate(parse_scenario(data, ROOT / "sim" / "scenarios" / "limit.yaml"))
    return str(info.value)


def _fastest_mode_growth(data) -> tuple[float, float]:
    """(measured, predicted) growth per step of the fastest damped mode over the loop's first 20 steps,
    run without the pre-check: measured from the C loop, predicted |1 - dt lambda|."""
    sc = parse_scenario(data, ROOT / "sim" / "scenarios" / "limit.yaml")
    model = generated_model(sc.robot)
    gains = resolve(sc, model)
    k_eff = sum(t.matrix for t in damping_terms(sc, model, gains, sc.q0))
    lam, modes = np.linalg.eig(np.linalg.solve(model.mass_matrix(sc.q0), k_eff))
    top = np.argmax(np.abs(lam))
    record = native.run(
        sc.robot.name,
        loop_config(sc, gains, measurement_noise(None, sc.dof, sc.n_steps, sc.dt)),
        sc.q0,
        sc.dq0,
        sc.n_steps,
    )
    amplitude = np.abs(np.linalg.solve(modes, record["dq"].T)[top])
    return (amplitude[20] / amplitude[0]) ** (1 / 20), abs(1 - sc.dt * lam[top])


@pytest.mark.parametrize("gain, controller, expression", DAMPED, ids=[c[1]["type"] for c in DAMPED])
def test_sampled_damping_limit_is_where_the_loop_turns_unstable(gain, controller, expression):
    """The refusal names the gain and the largest value that passes; just below it the loop's
    fastest mode shrinks every step, just above it grows, as |1 - dt lambda| predicts."""
    message = _refusal({**FREE, "controller": controller})
    assert f": controller.{gain}: breaks the sampled damping limit at q0" in message and expression in message, message
    largest = float(re.search(rf"the largest {gain} that passes there is ([0-9.e+-]+)$", message).group(1))
    for factor, stable in ((0.97, True), (1.03, False)):
        data = {**FREE, "controller": {**controller, gain: largest * factor}}
        measured, predicted = _fastest_mode_growth(data)
        assert abs(measured - predicted) < 5e-3, f"{gain} x{factor}: grows x{measured:.4f}, predicted x{predicted:.4f}"
        assert (measured < 1) == stable, f"{gain} = {largest * factor:.4g}: the mode grows x{measured:.4f} per step"
        if stable:
            simulate(parse_scenario(data, ROOT / "sim" / "scenarios" / "limit.yaml"))  # not refused


def test_wall_and_joint_friction_are_held_to_rk4s_limit_naming_the_field():
    wall = {"point": [-0.2, 0.0], "normal": [1.0, 0.0], "stiffness": 5e4, "damping": 300.0}
    base = {**FREE, "controller": {"type": "cartesian_impedance", "x_d": [-0.5, 0.5], "K": 40, "D": 50}}
    assert "wall.damping: breaks RK4's stability limit" in _refusal({**base, "wall": {**wall, "damping": 1e6}})
    assert "wall.stiffness: breaks RK4's stability limit" in _refusal({**base, "wall": {**wall, "stiffness": 1e9}})
    assert "joint_damping: breaks RK4's stability limit" in _refusal({**base, "joint_damping": [1e4, 0, 0]})


def test_every_shipped_scenario_is_within_the_sampled_limits():
    for path in sorted((ROOT / "sim" / "scenarios").glob("*.yaml")):
        sc = load_scenario(path)
        model = generated_model(sc.robot)
        check_sampled_limits(sc, model, resolve(sc, model))


def test_diverging_run_says_what_diverged_first_and_why():
    """A stiffness too fast for the held torque passes the damping limit, diverges in the
    loop, and the one line names K_p, the quantity that went first and the growing mode."""
    data = {**FREE, "duration": 2.0, "controller": {"type": "joint_pd", "q_d_deg": [0, 0, 0], "K_p": 1e5, "K_d": 1}}
    with pytest.raises(native.SimulationError) as info:
        simulate(parse_scenario(data, ROOT / "sim" / "scenarios" / "diverge.yaml"))
    message = str(info.value)
    assert "\n" not in message and message.startswith(
        f"{ROOT / 'sim' / 'scenarios' / 'diverge.yaml'}: controller.K_p: the state became non-finite"
    ), message
    assert re.search(r"joint \d's (speed|angle) \(d?q\[\d\]\) diverged first", message), message
    assert "per step, and none without K_p" in message and "reduce dt or stiffness" not in message, message


def test_diverging_run_without_a_sampled_cause_says_so():
    """A target 1e30 m away: the limits hold, so the line says the cause is unknown and gives the torque."""
    data = {**FREE, "duration": 1.0, "controller": {"type": "cartesian_impedance", "x_d": [1e30, 0], "K": 40, "D": 10}}
    with pytest.raises(
        native.SimulationError,
        match=r": run: the state became non-finite .* why unknown: .*"
        r"the torque there was 3\.\d+e\+31 N m$",
    ):
        simulate(parse_scenario(data, ROOT / "sim" / "scenarios" / "far.yaml"))
