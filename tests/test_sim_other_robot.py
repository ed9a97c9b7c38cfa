"""The simulator on a robot other than the report's: the 4-link arm of
robots/planar4.yaml, which generated/ does not hold, so its first scenario
generates it once into the build cache (sim/api.py) and builds its loop there.

- Free fall agrees with MuJoCo's RK4 on the same arm (an independent engine)
  to 1e-9 rad over 5 s (measured: 2.4e-15).
- The generated joint PD reaches its target on four joints.
- The report's 3-link law is not in this robot's controller table: a scenario
  asking for it is refused in one line naming controller.type; the report's
  3-link manipulability column is NaN while the exact measure is finite.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import sim_helpers
from mujoco_oracle import mjcf

from sim import api, native
from sim.gains import resolve
from sim.noise import measurement_noise
from sim.run import loop_config, loop_of
from sim.scenario import ScenarioError

ROOT = Path(__file__).resolve().parent.parent
ROBOT_FILE = "robots/planar4.yaml"
NAME = "arm4"


def _scenario(**extra):
    data = {"robot": f"../../{ROBOT_FILE}", "duration": 5.0, "dt": 1e-3, "q0_deg": [0, 30, -20, 10], **extra}
    return sim_helpers.inline_scenario(data, "arm4_inline")


def _run(sc):
    cfg = loop_config(sc, resolve(sc, None), measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt))
    return native.run(loop_of(sc), cfg, sc.q0, sc.dq0, sc.n_steps)


def test_the_robot_is_generated_into_the_cache_not_into_generated():
    loop = loop_of(_scenario())
    assert loop.dof == 4 and loop.api.folder != api.GENERATED.resolve(), loop.api.folder
    assert loop.api.folder.parent == (api.CACHE_DIR / "gen").resolve(), loop.api.folder
    assert not (api.GENERATED / "api" / f"{NAME}.json").exists(), "arm4 was generated into generated/"


def test_four_link_free_fall_matches_mujoco():
    sc = _scenario()
    assert sc.dof == 4
    ours = _run(sc)["q"]
    model = mujoco.MjModel.from_xml_string(mjcf(sc.robot, sc.joint_damping, sc.dt))
    data = mujoco.MjData(model)
    data.qpos[:] = sc.q0
    theirs = [data.qpos.copy()]
    for _ in range(sc.n_steps):
        mujoco.mj_step(model, data)
        theirs.append(data.qpos.copy())
    diff = np.abs(ours - np.array(theirs))
    k, j = np.unravel_index(int(diff.argmax()), diff.shape)
    assert np.abs(ours[-1] - ours[0]).max() > 0.5, "the arm did not fall"
    assert diff[k, j] < 1e-9, f"q{j + 1} at t = {k * sc.dt:.3f} s: ours {ours[k, j]!r}, MuJoCo {theirs[k][j]!r}"


def test_four_link_joint_pd_reaches_its_target():
    q_d = [-60.0, 20.0, 30.0, -15.0]
    sc = _scenario(
        duration=10.0, controller={"type": "joint_pd", "q_d_deg": q_d, "K_p": [40, 20, 10, 4], "K_d": [6, 3, 1, 0.3]}
    )
    q_end = np.degrees(_run(sc)["q"][-1])
    assert np.abs(q_end - q_d).max() < 1e-3, f"joint PD ends at {q_end} deg, target {q_d}"


def test_the_reports_three_link_law_is_refused_in_one_line():
    with pytest.raises(ScenarioError) as info:
        _scenario(
            controller={
                "type": "complete_control_report",
                "x_d": [0.5, 0.2],
                "K": 40,
                "D": 15,
                "D_null": 5,
                "lam": 1e-3,
            }
        )
    message = str(info.value)
    assert "\n" not in message and ": controller.type: expected one of none, " in message, message
    assert "operational_space_control" in message and "'complete_control_report'" in message, message


def test_the_reports_manipulability_column_is_nan_and_the_exact_one_finite():
    rec = _run(_scenario(duration=0.1))
    assert np.isnan(rec["manipulability"][:, 1]).all(), "the report's 3-link measure should be NaN on 4 links"
    assert np.isfinite(rec["manipulability"][:, 0]).all() and (rec["manipulability"][:, 0] > 0).all()
