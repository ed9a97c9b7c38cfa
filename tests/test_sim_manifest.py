"""The simulator reads the robot's manifest and builds its loop on first use.

- The controller codes, each controller's inputs and the parameter count the
  compiled loop reports (from the X-macro header) are the manifest's
  (api/<robot>.json) for the report's arm and the 4-link arm, whose codes differ
  (no complete_control_report: operational_space_control is 7); the codes the
  Python side sends are the manifest's too.
- The first build compiles into the cache; a second build of the same sources
  finds it there without compiling (same file, same mtime); a changed
  generated source builds a new library beside it and leaves the old one.
- A robot file generated/ does not hold is generated once into the cache
  (a second lookup does not derive again); the report's arm is found in
  generated/ without deriving.
- A robot generated into a temporary folder simulates from there with
  `python -m sim run --generated DIR`, leaving generated/ and the repository's
  tracked files as they were (git status), and generating nothing into the cache;
  a folder generated for other values is refused in one line.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sim_helpers
import yaml

from derive.robot import load_robot
from sim import api, build, native
from sim.gains import resolve
from sim.noise import measurement_noise
from sim.run import loop_config, loop_of
from sim.scenario import ScenarioError, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
PLANAR4 = ROOT / "robots" / "planar4.yaml"


def _loop_table(loop: native.NativeLoop) -> list[tuple[int, str, list[str]]]:
    ffi, lib = loop.ffi, loop.lib
    return [
        (
            code,
            ffi.string(lib.sim_controller_name(code)).decode(),
            ffi.string(lib.sim_controller_inputs(code)).decode().split(),
        )
        for code in range(lib.sim_controller_count())
    ]


@pytest.mark.parametrize("robot_file", ["planar3.yaml", "planar4.yaml"])
def test_the_loops_controller_table_and_parameter_count_are_the_manifests(robot_file):
    robot = load_robot(ROOT / "robots" / robot_file)
    loop = native.for_robot(robot)
    data = loop.api.data
    want = [(c["code"], c["name"], c["inputs"]) for c in data["controllers"]]
    assert _loop_table(loop) == want, f"{robot.name}: the loop's table {_loop_table(loop)} != manifest {want}"
    assert loop.lib.sim_controller_name(len(want)) == loop.ffi.NULL, "a code beyond the table has a name"
    assert loop.lib.sim_param_count() == data["param_count"] == sum(g["count"] for g in data["params"])
    for c in data["controllers"]:
        assert loop.controller_code(c["name"]) == c["code"]
    if robot.dof == 4:
        assert "complete_control_report" not in loop.api.controllers
        assert loop.controller_code("operational_space_control") == 7, "arm4's codes are its own table's"


def test_the_sent_code_and_parameters_follow_the_manifest():
    """loop_config's controller code and params vector, against the manifest's table and layout."""
    data = {
        "robot": "../../robots/planar4.yaml",
        "duration": 0.01,
        "q0_deg": [0, 30, -20, 10],
        "controller": {"type": "operational_space_control", "x_d": [0.5, 0.2], "K": 40, "D": 15, "D_null": 5},
    }
    sc = sim_helpers.inline_scenario(data)
    loop = loop_of(sc)
    cfg = loop_config(sc, resolve(sc, None), measurement_noise(None, 4, sc.n_steps, sc.dt))
    assert (
        cfg["controller"]
        == next(c["code"] for c in loop.api.data["controllers"] if c["name"] == "operational_space_control")
        == 7
    )
    for group in loop.api.data["params"]:
        got = cfg["params"][group["offset"] : group["offset"] + group["count"]]
        assert np.array_equal(got, group["values"]), f"params[{group['name']}] = {got}, manifest {group['values']}"
    assert np.array_equal(cfg["friction"], sc.joint_damping), "b defaults to the plant's joint damping"


def _copy_generated(dest: Path) -> Path:
    for sub in ("api", "c"):
        shutil.copytree(api.GENERATED / sub, dest / sub)
    return dest


def test_the_first_build_is_cached_and_a_changed_source_rebuilds(tmp_path, monkeypatch):
    gen, cache = _copy_generated(tmp_path / "gen"), tmp_path / "cache"
    first = build.build_library(api.read(gen, "arm3"), native=False, cache=cache)
    assert first.built and first.path.exists()
    mtime = first.path.stat().st_mtime_ns
    popen = build.subprocess.Popen

    def no_compiler(cmd, *args, **kwargs):
        raise AssertionError(f"the second build ran {cmd[0]}")

    monkeypatch.setattr(build.subprocess, "Popen", no_compiler)
    again = build.build_library(api.read(gen, "arm3"), native=False, cache=cache)
    monkeypatch.setattr(build.subprocess, "Popen", popen)
    assert not again.built and again.path == first.path and again.path.stat().st_mtime_ns == mtime, (
        "the second build of unchanged sources compiled again"
    )
    with (gen / "c" / "arm3.c").open("a", encoding="utf-8") as f:
        f.write("/* changed */\n")
    changed = build.build_library(api.read(gen, "arm3"), native=False, cache=cache)
    assert changed.built and changed.path != first.path, "a changed generated source reused the old library"
    assert first.path.stat().st_mtime_ns == mtime, "the old library was touched"
    assert sorted(p.name for p in cache.iterdir()) == sorted([first.path.parent.name, changed.path.parent.name]), (
        f"the cache holds more than the two libraries' folders: {sorted(p.name for p in cache.iterdir())}"
    )


def test_a_robot_not_in_generated_is_generated_into_the_cache_once(tmp_path, monkeypatch):
    calls = []

    def fake_generate(robot, folder):  # stands for python -m derive: copy a real generation of it
        calls.append(folder)
        shutil.copytree(native.for_robot(robot).api.folder, folder)
        return folder

    arm4 = load_robot(PLANAR4)
    native.for_robot(arm4)  # the real generation, in the build cache
    monkeypatch.setattr(api, "generate", fake_generate)
    first = api.generated_folder(arm4, cache=tmp_path)
    second = api.generated_folder(arm4, cache=tmp_path)
    assert first == second == api.cache_folder(arm4, tmp_path) and len(calls) == 1, calls
    assert (
        api.generated_folder(load_robot(ROOT / "robots" / "planar3.yaml"), cache=tmp_path) == api.GENERATED.resolve()
        and len(calls) == 1
    ), "the report's arm was not taken from generated/"


def _git_status() -> str:
    return subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout


def test_a_robot_generated_into_a_folder_simulates_from_there(tmp_path, arm4_generated):
    """`python -m derive --robot robots/planar4.yaml --out GEN` (the session's arm4_generated, made by that
    command) then `python -m sim run S --generated GEN` simulates from GEN alone."""
    before, cache_before = _git_status(), sorted((api.CACHE_DIR / "gen").glob("*"))
    gen = arm4_generated
    q_d = [-60.0, 20.0, 30.0, -15.0]
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        yaml.safe_dump(
            {
                "robot": str(PLANAR4),
                "duration": 10.0,
                "q0_deg": [0, 30, -20, 10],
                "output_every": 10.0,
                "controller": {"type": "joint_pd", "q_d_deg": q_d, "K_p": [40, 20, 10, 4], "K_d": [6, 3, 1, 0.3]},
            }
        ),
        encoding="utf-8",
    )
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "sim", "run", str(scenario), "--generated", str(gen), "--out", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    q_end = np.degrees([rows[f"q{i}"][-1] for i in range(1, 5)])
    assert np.abs(q_end - q_d).max() < 1e-3, f"joint PD from {gen} ends at {q_end} deg, target {q_d}"
    assert _git_status() == before, "the run changed the repository's files"
    assert sorted((api.CACHE_DIR / "gen").glob("*")) == cache_before, "the run generated into the cache"


def test_a_folder_generated_for_other_values_is_refused_in_one_line(tmp_path):
    gen = _copy_generated(tmp_path / "gen")
    robot = tmp_path / "heavier.yaml"
    robot.write_text(
        (ROOT / "robots" / "planar3.yaml").read_text(encoding="utf-8").replace("mass: 3", "mass: 4", 1),
        encoding="utf-8",
    )
    data = {"robot": str(robot), "duration": 1.0, "q0_deg": [0, 0, 0], "controller": {"type": "gravity_compensation"}}
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, tmp_path / "s.yaml", generated=gen)
    message = str(info.value)
    assert "\n" not in message and ": robot: " in message and "mass[0] = 3, the robot file has 4" in message, message
