"""Scenario files: every shipped scenario validates; a malformed one is refused
with one line naming the file and the field, before anything is written."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml
from sim_helpers import SCENARIOS, scenario_data

from sim.__main__ import main
from sim.scenario import CONTROLLERS, ScenarioError, load_scenario, parse_scenario

# Task 16: the report's law (dynamic projector, static projector, none) + operational space (with, without),
# and the joint reading (joint PD + g - N D_null dq: without, dynamic, static).
TASKS_WITH_RUNS = {2: 1, 3: 1, 4: 1, 5: 3, 6: 1, 7: 3, 8: 2, 9: 3, 10: 3, 11: 1, 12: 3, 16: 8, 17: 4}

BASE = {
    "robot": "../../robots/planar3.yaml",
    "duration": 1.0,
    "dt": 0.001,
    "q0_deg": [90, -45, 35],
    "controller": {"type": "cartesian_impedance", "x_d": [-0.5, 0.5], "K": 40, "D": 50},
    "observer": {"K_I": 10},
    "wall": {"point": [-0.2, 0.0], "normal": [1.0, 0.0], "stiffness": 5e4, "damping": 300.0},
    "noise": {"seed": 1, "q": {"power": 1e-4, "sample_time": 0.1}},
}


def _with(path: list, value):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


_DELETE = object()

MALFORMED = [
    # (id, data, field named in the message, words of the problem)
    ("missing_robot", _with(["robot"], _DELETE), "robot", "missing"),
    ("robot_not_found", _with(["robot"], "../../robots/nope.yaml"), "robot", "cannot read"),
    ("missing_duration", _with(["duration"], _DELETE), "duration", "missing"),
    ("negative_duration", _with(["duration"], -1.0), "duration", "must be > 0"),
    ("duration_not_whole_steps", _with(["duration"], 1.0005), "duration", "whole number of steps"),
    ("dt_is_text", _with(["dt"], "fast"), "dt", "expected a number"),
    ("q0_missing", _with(["q0_deg"], _DELETE), "q0_deg", "missing"),
    ("q0_wrong_length", _with(["q0_deg"], [1, 2]), "q0_deg", "expected 3 numbers"),
    ("q0_nan", _with(["q0_deg"], [float("nan"), 0, 0]), "q0_deg[0]", "finite"),
    ("unknown_top_key", {**BASE, "gravity": 9.81}, "gravity", "unknown key"),
    ("unknown_controller", _with(["controller", "type"], "lqr"), "controller.type", "expected one of"),
    ("impedance_missing_D", _with(["controller", "D"], _DELETE), "controller.D", "missing"),
    ("impedance_two_targets", _with(["controller", "q_d_deg"], [0, 0, 0]), "controller.x_d", "exactly one"),
    ("gain_wrong_shape", _with(["controller", "K"], [[1, 0, 0], [0, 1, 0]]), "controller.K[0]", "expected 2 numbers"),
    ("gain_wrong_rows", _with(["controller", "K"], [[1, 0], [0, 1], [0, 0]]), "controller.K", "expected 2 rows"),
    ("gain_not_psd", _with(["controller", "K"], -5), "controller.K", "positive semidefinite"),
    ("pd_gain_for_impedance", _with(["controller", "K_p"], 10), "controller.K_p", "unknown key"),
    ("wall_zero_normal", _with(["wall", "normal"], [0, 0]), "wall.normal", "zero vector"),
    ("wall_missing_stiffness", _with(["wall", "stiffness"], _DELETE), "wall.stiffness", "missing"),
    ("noise_without_seed", _with(["noise", "seed"], _DELETE), "noise.seed", "non-negative integer"),
    (
        "noise_sample_time_off_grid",
        _with(["noise", "q", "sample_time"], 0.00015),
        "noise.q.sample_time",
        "whole number of steps",
    ),
    ("observer_too_fast", _with(["observer", "K_I"], 2000), "observer.K_I", "K_I dt"),
    ("joint_damping_negative", {**BASE, "joint_damping": [1, -1, 1]}, "joint_damping[1]", ">= 0"),
    ("both_q0_and_q0_deg", {**BASE, "q0": [0, 0, 0]}, "q0", "not both"),
    (
        "damping_design_unknown",
        {
            **BASE,
            "controller": {
                "type": "joint_pd",
                "q_d_deg": [0, 0, 0],
                "K_p": 10,
                "K_d": {"design": "pole_placement", "zeta": 1},
            },
        },
        "controller.K_d.design",
        "expected one of",
    ),
    (
        "avoidance_without_threshold",
        {
            **BASE,
            "controller": {"type": "complete_control", "x_d": [0, 0.5], "K": 40, "D": 15, "D_null": 5, "k_s": 0.01},
        },
        "controller.m_threshold",
        "must be > 0",
    ),
    (
        "report_avoidance_without_eps",
        {
            **BASE,
            "controller": {
                "type": "complete_control_report",
                "x_d": [0.8, 0],
                "K": 40,
                "D": 15,
                "D_null": 5,
                "k_s": 1e-3,
                "m_threshold": 0.03,
                "eps": 0,
            },
        },
        "controller.eps",
        "must be > 0",
    ),
    ("figures_unknown_panel", {**BASE, "figures": ["bode"]}, "figures", "expected a list of panels"),
    (
        "osc_negative_friction",
        {
            **BASE,
            "controller": {
                "type": "operational_space_control",
                "x_d": [0, 0.5],
                "K": 15,
                "D": 4,
                "D_null": 5,
                "friction": [1, -1, 1],
            },
        },
        "controller.friction[1]",
        ">= 0",
    ),
    (
        "osc_avoidance_gain",
        {
            **BASE,
            "controller": {
                "type": "operational_space_control",
                "x_d": [0, 0.5],
                "K": 15,
                "D": 4,
                "D_null": 5,
                "k_s": 0.01,
            },
        },
        "controller.k_s",
        "unknown key",
    ),
]


@pytest.mark.parametrize("case_id, data, field, problem", MALFORMED, ids=[m[0] for m in MALFORMED])
def test_malformed_scenario_is_one_line_naming_file_and_field(tmp_path, case_id, data, field, problem):
    path = SCENARIOS / f"{case_id}.yaml"  # resolved there, never written
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, path)
    message = str(err.value)
    assert "\n" not in message, f"message spans lines: {message!r}"
    assert message.startswith(f"{path}: {field}: "), f"expected '{path}: {field}: ...', got {message!r}"
    assert problem in message, f"expected {problem!r} in {message!r}"


def test_invalid_yaml_names_line_and_column(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("robot: x\nduration: [1, 2\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as err:
        load_scenario(bad)
    assert str(err.value).startswith(f"{bad}: <file>: invalid YAML at line"), str(err.value)


def test_robot_file_error_is_reported_through_the_scenario(tmp_path):
    robot = tmp_path / "bad_robot.yaml"
    robot.write_text("name: arm3\ngravity: 9.81\nlinks: []\n", encoding="utf-8")
    data = {"robot": "bad_robot.yaml", "duration": 1.0, "q0_deg": [0, 0, 0]}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, tmp_path / "s.yaml")
    assert str(err.value).startswith(f"{tmp_path / 's.yaml'}: robot: {robot}: links: need at least 2"), str(err.value)


def test_malformed_scenario_on_the_command_line_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump({**_with(["duration"], -1.0), "robot": str(SCENARIOS / "../../robots/planar3.yaml")}),
        encoding="utf-8",
    )
    out = tmp_path / "out"
    status = main(["run", str(bad), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert status == 2, f"exit status {status}"
    assert err == f"error: {bad}: duration: must be > 0, got -1.0", err
    assert not out.exists(), f"{out} was created for a rejected scenario"


def test_free_fall_scenario_needs_only_robot_duration_dt_q0_deg():
    sc = parse_scenario(
        {"robot": "../../robots/planar3.yaml", "duration": 2.0, "dt": 0.001, "q0_deg": [-60, -30, 20]},
        SCENARIOS / "minimal.yaml",
    )
    assert sc.controller.type == "none" and sc.wall is None and sc.noise is None and sc.observer_gain is None
    assert np.allclose(sc.q0, np.radians([-60, -30, 20]), rtol=0, atol=1e-15), sc.q0
    assert np.array_equal(sc.joint_damping, [1.0, 1.0, 1.0]), f"robot file's damping expected, got {sc.joint_damping}"
    assert sc.n_steps == 2000, sc.n_steps


def test_joint_damping_override_replaces_the_robot_files_friction():
    sc = parse_scenario(
        {"robot": "../../robots/planar3.yaml", "duration": 1.0, "q0_deg": [0, 0, 0], "joint_damping": [0.0, 0.5, 2.0]},
        SCENARIOS / "override.yaml",
    )
    assert np.array_equal(sc.joint_damping, [0.0, 0.5, 2.0]), sc.joint_damping


def test_gain_forms_scalar_diagonal_and_full_matrix():
    def gain(value):
        data = copy.deepcopy(BASE)
        data["controller"]["K"] = value
        return parse_scenario(data, SCENARIOS / "gains.yaml").controller.K

    assert np.array_equal(gain(40), 40 * np.eye(2))
    assert np.array_equal(gain([40, 20]), np.diag([40.0, 20.0]))
    assert np.array_equal(gain([[40, 1], [1, 20]]), np.array([[40.0, 1.0], [1.0, 20.0]]))


def test_every_shipped_scenario_validates_and_tasks_have_their_runs():
    counts: dict[int, int] = {}
    for path in sorted(SCENARIOS.glob("*.yaml")):
        sc = load_scenario(path)
        assert sc.task is not None, f"{path.name}: no task number"
        assert sc.report.get("claim"), f"{path.name}: report.claim missing"
        counts[sc.task] = counts.get(sc.task, 0) + 1
    assert counts == TASKS_WITH_RUNS, f"runs per task {counts}, expected {TASKS_WITH_RUNS}"


def test_scenarios_hold_the_reports_numbers():
    """Spot checks that the files carry the report's values (not tuned copies)."""
    t10 = scenario_data("task10_observer_wall")
    assert t10["wall"]["point"] == [-0.2, 0.0] and t10["wall"]["normal"] == [1.0, 0.0]
    assert t10["controller"]["x_d"] == [-0.5, 0.5] and t10["q0_deg"] == [90, -45, 35]
    t11 = scenario_data("task11_observer_noise")["noise"]
    assert (t11["seed"], t11["q"]["power"], t11["dq"]["power"], t11["q"]["sample_time"]) == (23341, 1e-4, 1e-7, 0.1)
    assert sorted(scenario_data(f"task12_observer_gain_{k}")["observer"]["K_I"] for k in ("0_05", "0_2", "1")) == [
        0.05,
        0.2,
        1,
    ]
    t16 = scenario_data("task16_with_nullspace_damping")["controller"]
    assert (t16["q_d_deg"], t16["K"], t16["D"], t16["D_null"]) == ([-120, 45, -110], 15, 4, 5)
    gains5 = sorted(
        (scenario_data(f"task05_pd_{k}")["controller"]["K_p"], scenario_data(f"task05_pd_{k}")["controller"]["K_d"])
        for k in ("underdamped", "overdamped", "well_damped")
    )
    assert gains5 == [(50, 180), (100, 5), (150, 100)], gains5
    assert Path(SCENARIOS / "task08_impedance_unreachable.yaml").exists()


def test_cartesian_laws_default_eps_and_lam_to_the_generated_functions_defaults():
    """A complete_control / operational_space_control scenario without eps and lam runs with the defaults
    of the generated numpy functions' signatures (the code the C loop is printed beside), and an explicit
    lam: 0 stays 0; fails when the simulator keeps its own copy of a default (it was lam = 0 before)."""
    import inspect

    from sim_helpers import numpy_module

    arm = numpy_module()
    for law in ("complete_control", "complete_control_static", "complete_control_report", "operational_space_control"):
        want = {
            name: p.default
            for name, p in inspect.signature(getattr(arm, law)).parameters.items()
            if name in ("eps", "lam")
        }
        data = {**BASE, "controller": {"type": law, "x_d": [-0.5, 0.5], "K": 40, "D": 50, "D_null": 5}}
        c = parse_scenario(copy.deepcopy(data), SCENARIOS / "defaults.yaml").controller
        assert want["lam"] > 0 and c.lam == want["lam"], (law, c.lam, want)
        if "eps" in want:
            assert c.eps == want["eps"], (law, c.eps, want)
        data["controller"]["lam"] = 0
        assert parse_scenario(data, SCENARIOS / "defaults.yaml").controller.lam == 0.0, law


def test_every_shipped_scenario_of_a_damped_law_states_its_lam():
    """Each shipped scenario whose law takes lam writes it out, so the report's numbers never follow a
    change of the generated default; fails naming a file that relies on the default."""
    firmware = SCENARIOS.parents[1] / "firmware" / "scenarios"
    for path in sorted(SCENARIOS.glob("*.yaml")) + sorted(firmware.glob("*.yaml")):
        controller = yaml.safe_load(path.read_text(encoding="utf-8")).get("controller") or {}
        if "lam" in (CONTROLLERS.get(controller.get("type"), ((), ()))[1]):
            assert "lam" in controller, f"{path.name}: {controller.get('type')} without an explicit lam"
