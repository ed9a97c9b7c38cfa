"""Independent oracle: MuJoCo simulates the same arm (built from the robot
file, RK4, same step, same joint damping) and must agree with the C loop."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco_oracle import mjcf
from sim_helpers import ARM3, free_motion, mujoco_free_motion, run_inline, worst

from derive import load_robot


# Undamped starts can be chaotic (from [90, -45, 35] rounding differences grow to 1e-3 rad
# in 5 s), so the cases stay where the two engines' rounding does not explode.
@pytest.mark.parametrize(
    "q0_deg, damping",
    [([-60, -30, 20], None), ([-60, -30, 20], [0.0, 0.0, 0.0]), ([10, 80, -120], [0.2, 0.2, 0.2])],
    ids=["task2_start_robot_damping", "task2_start_undamped", "light_damping_other_start"],
)
def test_mujoco_rk4_agrees_with_the_c_loop_to_1e_6_rad_over_5_s(q0_deg, damping):
    r = run_inline(free_motion(q0_deg, 5.0, dt=1e-3, joint_damping=damping))
    sc, tr = r.scenario, r.trajectory
    q_mj = mujoco_free_motion(sc.robot, sc.q0, sc.dq0, sc.joint_damping, 5.0, sc.dt)
    assert q_mj.shape == tr.q.shape, f"MuJoCo rows {q_mj.shape} vs ours {tr.q.shape}"
    ok = np.abs(tr.q - q_mj).max() < 1e-6
    assert ok, worst("q", tr.q, q_mj, tr.t)


def test_mjcf_carries_the_robot_files_masses_inertias_and_damping():
    robot = load_robot(ARM3)
    model = mujoco.MjModel.from_xml_string(mjcf(robot, [1.0, 0.5, 0.25], 1e-3))
    assert model.nq == 3 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.allclose(model.opt.gravity, [0.0, -9.81, 0.0])
    assert np.allclose(model.body_mass[1:], [3.0, 3.0, 3.0]), model.body_mass
    assert np.allclose(model.body_inertia[1:, 2], 1 / 36), model.body_inertia
    assert np.allclose(model.body_ipos[1:, 0], 1 / 6), model.body_ipos
    assert np.allclose(model.dof_damping, [1.0, 0.5, 0.25]), model.dof_damping
