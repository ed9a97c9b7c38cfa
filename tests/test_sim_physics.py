"""The plant and the loop: the report's Tasks 2-8 facts, energy conservation,
the fixed-step error against tight references, and refusals of bad input.

Oracles: SymPy energies and gravity of derive/ (not the generated C), scipy
DOP853 at 1e-12, finite differences of the recorded pose, the numpy module
generated/python/<robot>.py for the sampled-data reference's control law.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from sim_helpers import (
    ARM3,
    SCENARIOS,
    energy_functions,
    free_motion,
    numpy_module,
    reference_free_motion,
    reference_zoh,
    run,
    run_inline,
    worst,
)

from derive import derive_model, load_robot
from sim import native
from sim.model import generated_model
from sim.native import SimulationError
from sim.run import loop_config
from sim.scenario import ScenarioError


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def test_free_fall_settles_hanging_straight_down():
    r = run("task02_free_fall")
    tr = r.trajectory
    err = np.degrees(_wrap(tr.q[-1] - np.radians([-90, 0, 0])))
    assert np.abs(err).max() < 0.01, f"q(60 s) = {np.degrees(tr.q[-1])} deg, expected [-90, 0, 0] within 0.01 deg"
    swinging = np.abs(tr.dq[(tr.t > 4.5) & (tr.t < 5.5)]).max()
    assert swinging > 0.1, f"at 5 s the arm should still swing (SPEC: friction 1 N m s/rad), max |dq| {swinging}"


def test_free_fall_tcp_settles_at_0_minus_1_minus_90_deg():
    tr = run("task03_tcp_pose_velocity").trajectory
    assert np.abs(tr.pose[-1, :2] - [0.0, -1.0]).max() < 1e-3, f"TCP at rest {tr.pose[-1, :2]}, expected [0, -1]"
    assert abs(np.degrees(tr.pose[-1, 2]) + 90) < 0.01, f"phi {np.degrees(tr.pose[-1, 2])} deg, expected -90"
    assert np.abs(tr.tcp_velocity[-1]).max() < 1e-3, f"TCP velocity at rest {tr.tcp_velocity[-1]}"


def test_recorded_tcp_velocity_is_the_time_derivative_of_the_recorded_pose():
    tr = run("task03_tcp_pose_velocity", duration=3.0).trajectory
    dt = tr.t[1] - tr.t[0]
    p = tr.pose
    # Five-point stencil: O(dt^4 |x^(5)|) - far below 1e-6 - while a wrong J or J dq is O(1).
    rate = (-p[4:] + 8 * p[3:-1] - 8 * p[1:-3] + p[:-4]) / (12 * dt)
    recorded = tr.tcp_velocity[2:-2]
    ok = np.abs(rate - recorded).max() < 1e-6
    assert ok, worst("dpose/dt", rate, recorded, tr.t[2:-2])


def test_gravity_compensation_holds_q0_within_1e_6_rad_over_10_s():
    r = run("task04_gravity_compensation")
    tr = r.trajectory
    assert tr.t[-1] == pytest.approx(10.0)
    dev = np.abs(tr.q - r.scenario.q0)
    assert dev.max() < 1e-6, worst("q - q0", tr.q, np.broadcast_to(r.scenario.q0, tr.q.shape), tr.t)


@pytest.mark.parametrize("name, tol", [("task05_pd_well_damped", 1e-5), ("task05_pd_underdamped", 1e-3)])
def test_joint_pd_with_gravity_compensation_reaches_q_d(name, tol):
    r = run(name)
    err = np.abs(r.trajectory.q[-1] - r.gains.q_d)
    assert err.max() < tol, f"{name}: |q(10 s) - q_d| = {err} rad, expected < {tol}"


def test_pd_without_gravity_compensation_settles_at_kp_inverse_g_error():
    """q_ss - q_d = -K_p^-1 g(q_ss), with g from derive's SymPy (not the generated C)."""
    r = run("task06_pd_without_gravity_compensation")
    q_ss = r.trajectory.q[-1]
    m = derive_model(3)
    g = sp.lambdify([list(m.state.q)], m.numeric("gravity_torque", m.params.values(load_robot(ARM3))), "numpy")
    predicted = -np.linalg.solve(r.gains.K_p, np.asarray(g(q_ss), dtype=float).ravel())
    error = q_ss - r.gains.q_d
    assert np.abs(error).max() > np.radians(1.0), f"no visible steady-state error: {np.degrees(error)} deg"
    assert np.abs(error - predicted).max() < 1e-6, worst("q_ss - q_d vs -K_p^-1 g", error, predicted)


def test_impedance_reaches_the_reachable_target_within_1_mm():
    r = run("task08_impedance_reachable")
    err = np.linalg.norm(r.trajectory.pose[-1, :2] - [0.0, 0.5])
    assert err < 1e-3, f"TCP {r.trajectory.pose[-1, :2]} is {err * 1e3:.3f} mm from [0, 0.5]"


def test_unreachable_target_gives_no_nan_and_stops_stretched_at_the_reach():
    tr = run("task08_impedance_unreachable").trajectory
    for name in ("q", "dq", "tau", "pose"):
        assert np.all(np.isfinite(getattr(tr, name))), f"{name} has non-finite entries"
    reach = np.linalg.norm(tr.pose[-1, :2])
    assert reach == pytest.approx(1.0, abs=1e-3), f"TCP distance {reach}, expected the full reach 1 m"
    assert np.abs(tr.pose[-1, :2] - [0.0, 1.0]).max() < 1e-3, f"TCP {tr.pose[-1, :2]}, expected [0, 1]"
    assert tr.manipulability[-1] < 1e-3, f"stretched arm should be singular, m = {tr.manipulability[-1]}"


def test_undamped_unforced_motion_conserves_energy_to_1e_6_over_10_s():
    r = run_inline(free_motion([-60, -30, 20], 10.0, dt=1e-3, joint_damping=[0, 0, 0]))
    tr = r.trajectory
    kinetic, potential = energy_functions()
    t_, v_ = kinetic(tr.q.T, tr.dq.T), potential(tr.q.T)
    energy = t_ + v_
    rel = np.abs(energy - energy[0]) / abs(energy[0])
    assert t_.max() > 1.0, "the test motion must exchange energy (max T > 1 J)"
    assert rel.max() < 1e-6, f"|E - E0| / |E0| = {rel.max():.3g} at t = {tr.t[rel.argmax()]:.3f} s"


def test_fixed_step_rk4_free_fall_within_1e_8_rad_of_dop853_over_5_s():
    r = run_inline(free_motion([-60, -30, 20], 5.0))
    sc, tr = r.scenario, r.trajectory
    t_eval = tr.t[::50]
    ref = reference_free_motion(generated_model(sc.robot), sc.q0, sc.dq0, sc.joint_damping, t_eval)
    assert np.abs(tr.q[::50] - ref).max() < 1e-8, worst("q", tr.q[::50], ref, t_eval)


def test_sampled_data_pd_within_5e_8_rad_of_a_zoh_reference():
    """Task 7 (zeta = 1), first 0.5 s: tau held per step in both; the reference's
    law and dynamics are the generated numpy module, integrated by DOP853."""
    r = run("task07_sqrt_damping_zeta_1_0", duration=0.5)
    sc, g, tr = r.scenario, r.gains, r.trajectory
    mod = numpy_module()

    class NumpyModel:
        forward_dynamics = staticmethod(mod.forward_dynamics)

    ref = reference_zoh(
        NumpyModel,
        lambda q, dq: mod.joint_pd(q, dq, g.q_d, g.K_p, g.K_d),
        sc.q0,
        sc.dq0,
        sc.joint_damping,
        sc.dt,
        sc.n_steps,
    )
    # Measured: 6.4e-9 rad and 8.8e-8 rad/s; the bounds leave a factor ~8 for compiler/libm differences.
    q_ok, dq_ok = np.abs(tr.q - ref[:, :3]).max() < 5e-8, np.abs(tr.dq - ref[:, 3:]).max() < 1e-6
    assert q_ok, worst("q", tr.q, ref[:, :3], tr.t)
    assert dq_ok, worst("dq", tr.dq, ref[:, 3:], tr.t)


def test_nan_initial_state_is_refused_by_the_loop():
    r = run("task04_gravity_compensation", duration=0.01)
    cfg = loop_config(r.scenario, r.gains, {"q": None, "dq": None})
    with pytest.raises(SimulationError, match=r"^t=0 s: q0 or dq0 is not finite$"):
        native.run(r.scenario.robot.name, cfg, np.array([np.nan, 0.0, 0.0]), np.zeros(3), 10)


def test_exact_projector_at_a_singular_start_fails_with_one_line_not_garbage():
    data = {
        **free_motion([0, 0, 0], 0.5),
        "controller": {"type": "complete_control", "x_d": [0, 0.5], "K": 40, "D": 15, "D_null": 5, "lam": 0.0},
    }
    with pytest.raises(SimulationError) as err:
        run_inline(data)
    assert str(err.value).startswith(f"{SCENARIOS / 'inline.yaml'}: t=0 s: controller returned a non-finite torque"), (
        str(err.value)
    )
    assert "\n" not in str(err.value)


def test_a_step_too_large_for_the_gains_is_refused_before_the_run_naming_the_gain():
    """K_d = 180 I at dt = 1 ms breaks the sampled damping limit (dt lambda_max(M^-1 K_d) = 9.4 >= 2):
    refused before the loop runs, naming K_d (tests/test_input_rules.py proves the limit)."""
    with pytest.raises(
        ScenarioError,
        match=r"task05_pd_overdamped\.yaml: controller\.K_d: breaks the sampled damping "
        r"limit at q0: dt \* lambda_max\(M\^-1 K_d\) = 9\.\d+",
    ):
        run("task05_pd_overdamped", dt=0.001)
