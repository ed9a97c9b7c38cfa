"""Task 16 read in joint space (issue 12), and the operational-space law's 1 mm at dt <= 0.25 ms.

The report gives Task 16 3 x 3 joint gains and a joint target q_d; under the joint reading the law is
tau = -K_p (q - q_d) - K_d dq + g(q) - N D_null dq (joint_pd_nullspace_damping, the static projector's
twin joint_pd_nullspace_damping_static), generated like every other law and run by the simulator from
the manifest alone. The oracles here are independent of the derivation: the projectors are rebuilt
with numpy's linear algebra from M and J, and each step-response number is recomputed from the
trajectory, not through sim.analysis.
"""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import numpy_module, run

from sim.model import generated_model
from sim.verdicts import TASK16_TCP_BOUND, nullspace
from sim.verdicts.check import NO_CLAIM
from sim.verdicts.response import NO_OVERSHOOT_PCT, OSCILLATION_CROSSINGS
from sim.verdicts.summary import Context
from sim.verdicts.tolerances import FINAL_ANGLE_TOL_DEG

UNDAMPED, DAMPED, STATIC = "task16_joint_undamped", "task16_joint_damped", "task16_joint_damped_static"
JOINT_RUNS = (UNDAMPED, DAMPED, STATIC)
FRICTIONS = (0.0, 0.1, 1.0)  # N m s/rad on every joint: issue 12's sweep (1 = the robot file's, the headline)
SETTLE_FRACTION = 0.02  # our own 2 % band, restated here so the oracle does not read sim.analysis
# lam = 0 (the scenarios' exact projector) makes the generated Python laws warn; the states here are regular.
pytestmark = pytest.mark.filterwarnings("ignore:.*lam = 0 removes the regularisation:RuntimeWarning")


def _run(name, b):
    return run(name, joint_damping=[b] * 3)


def _response(r, joint):
    """(overshoot % of the step, sign changes of q - q_d outside the 2 % band, 2 % settling time s or None)
    of one joint, straight from the trajectory."""
    tr, q0, q_d = r.trajectory, r.scenario.q0, r.gains.q_d
    step = q_d[joint] - q0[joint]
    e = tr.q[:, joint] - q_d[joint]
    overshoot = 100.0 * max(0.0, float(np.max(e * np.sign(step)))) / abs(step)
    band = SETTLE_FRACTION * abs(step)
    outside = np.abs(e) > band
    signs = np.sign(e[outside])
    crossings = int(np.sum(signs[1:] != signs[:-1]))
    idx = np.nonzero(outside)[0]
    settle = None if idx[-1] == tr.t.size - 1 else float(tr.t[idx[-1] + 1])
    return overshoot, crossings, settle


def _lead(r) -> int:
    return int(np.argmax(np.abs(r.gains.q_d - r.scenario.q0)))


def _projectors(q):
    """(dynamically consistent, static) nullspace projectors at q, from numpy's inverse and pseudo-inverse
    of the generated M and translational J (lam = 0)."""
    mod = numpy_module()
    m = mod.mass_matrix(q)
    jt = mod.jacobian(q)[:2, :]
    minv = np.linalg.inv(m)
    dyn = np.eye(3) - jt.T @ np.linalg.inv(jt @ minv @ jt.T) @ jt @ minv
    return dyn, np.eye(3) - np.linalg.pinv(jt) @ jt


def test_generated_joint_laws_are_joint_pd_plus_g_minus_projected_damping_on_random_states():
    """On 50 seeded random states and gains, joint_pd_nullspace_damping (numpy module) equals
    -K_p (q - q_d) - K_d dq + g(q) - N D_null dq with N rebuilt from numpy's inverse of M, and the _static
    twin the same with N = I - pinv(J) J; the dynamic one's torque minus the joint PD adds no TCP
    acceleration (J M^-1 (tau - tau_pd) = 0). Fails if a law uses the other projector, drops g or the
    nullspace term, or the sign of either."""
    mod = numpy_module()
    rng = np.random.default_rng(1612)
    for _ in range(50):
        q, dq, q_d = rng.uniform(-np.pi, np.pi, 3), rng.normal(0, 2, 3), rng.uniform(-np.pi, np.pi, 3)
        if abs(np.sin(q[1])) < 0.2:  # keep away from the singular set, where lam = 0 is not defined
            continue
        k_p, k_d, d_null = (rng.normal(0, 10, (3, 3)) for _ in range(3))
        dyn, static = _projectors(q)
        pd = -k_p @ (q - q_d) - k_d @ dq + mod.gravity_torque(q)
        for fn, n in (("joint_pd_nullspace_damping", dyn), ("joint_pd_nullspace_damping_static", static)):
            got = getattr(mod, fn)(q, dq, q_d, k_p, k_d, d_null, 0.0)
            want = pd - n @ d_null @ dq
            assert np.allclose(got, want, rtol=1e-9, atol=1e-9), f"{fn} at q = {q}: {got} vs {want}"
        jt = mod.jacobian(q)[:2, :]
        tau0 = mod.joint_pd_nullspace_damping(q, dq, q_d, k_p, k_d, d_null, 0.0) - mod.joint_pd(q, dq, q_d, k_p, k_d)
        acc = jt @ np.linalg.solve(mod.mass_matrix(q), tau0)
        assert np.abs(acc).max() < 1e-9 * max(1.0, np.abs(tau0).max()), f"J M^-1 tau_0 = {acc} at q = {q}"


@pytest.mark.parametrize("name", [DAMPED, STATIC])
def test_the_loop_runs_the_new_law_from_the_manifest(name):
    """The C loop, given only the manifest's controller table, dispatches to the new law: its torque on
    every recorded row equals the generated numpy law on the same measurements, and its task column is
    joint_pd (the law without -N D_null dq). Fails if the loop runs another controller or task part."""
    r = run(name)
    tr, g = r.trajectory, r.gains
    mod = numpy_module()
    fn = "joint_pd_nullspace_damping" + ("_static" if name == STATIC else "")
    want = getattr(mod, fn)(tr.q_meas, tr.dq_meas, g.q_d, g.K_p, g.K_d, g.D_null, g.lam)
    assert np.abs(tr.tau - want).max() < 1e-9 * np.abs(want).max(), f"{name}: loop torque differs from {fn}"
    pd = mod.joint_pd(tr.q_meas, tr.dq_meas, g.q_d, g.K_p, g.K_d)
    assert np.abs(tr.tau_nullspace - (tr.tau - pd)).max() < 1e-9 * np.abs(want).max(), "tau_task is not joint_pd"
    assert np.abs(tr.tau_nullspace).max() > 1.0, "the nullspace term is not exercised"


@pytest.mark.parametrize("b", FRICTIONS)
def test_joint_reading_gives_the_reports_picture_for_the_joint_with_the_largest_step(b):
    """At each plant friction b: without nullspace damping the joint with the largest step (joint 1)
    crosses q_d OSCILLATION_CROSSINGS times or more; with the dynamically consistent N it overshoots at
    most NO_OVERSHOOT_PCT, does not swing, settles (2 %) sooner, and every joint ends within
    FINAL_ANGLE_TOL_DEG of q_d (K_p pulls every joint there: erratum 13 is the Cartesian reading's).
    The static projector's joint 1 still overshoots past NO_OVERSHOOT_PCT. Fails if the law loses its
    damping, projects with the wrong N, or ends away from q_d."""
    undamped, damped, static = (_run(n, b) for n in JOINT_RUNS)
    j = _lead(damped)
    ov_u, cr_u, ts_u = _response(undamped, j)
    ov_d, cr_d, ts_d = _response(damped, j)
    assert cr_u >= OSCILLATION_CROSSINGS, f"b = {b}: undamped joint {j + 1} crosses q_d {cr_u} times ({ov_u:.3g} %)"
    assert ov_d <= NO_OVERSHOOT_PCT and cr_d < OSCILLATION_CROSSINGS, (
        f"b = {b}: damped joint {j + 1} overshoots {ov_d:.3g} % with {cr_d} crossings"
    )
    assert ts_d is not None and (ts_u is None or ts_d < ts_u), f"b = {b}: settles at {ts_d} s vs {ts_u} s"
    end = np.degrees(np.abs(np.angle(np.exp(1j * (damped.trajectory.q[-1] - damped.gains.q_d)))))
    assert end.max() < FINAL_ANGLE_TOL_DEG, f"b = {b}: joints end {end} deg from q_d"
    assert _response(static, j)[0] > NO_OVERSHOOT_PCT, f"b = {b}: the static projector also removes the overshoot"


def _checks(runs):
    return nullspace.task_16(runs, Context({r.scenario.name: r for r in runs}, generated_model))


def _cartesian_and_joint_runs():
    names = (
        "task16_without_nullspace_damping",
        "task16_with_nullspace_damping",
        "task16_with_static_nullspace_damping",
        "task16_operational_space_damped",
        "task16_operational_space_undamped",
    ) + JOINT_RUNS
    return [run(n) for n in names]


def _joint_checks(checks):
    return [c for c in checks if c.what.startswith("joint reading")]


def test_joint_reading_checks_state_the_runs_numbers_and_their_verdicts():
    """task_16's joint-reading checks (headline b): oscillation, joint 1's overshoot and the settling
    match with the numbers recomputed here from the trajectories; the other joints' overshoot differs
    (joint 2 overshoots past NO_OVERSHOOT_PCT at this b) and says which joint; the static projector is
    "no claim in the report"; the Cartesian reading's erratum 12 and 13 reasons say which reading they
    hold under. Fails if a number is typed or from another run, or a verdict is claimed it does not have."""
    runs = _cartesian_and_joint_runs()
    by = {r.scenario.name: r for r in runs}
    checks = _checks(runs)
    joint = _joint_checks(checks)
    assert len(joint) == 7, [c.what for c in joint]
    osc, lead, others, settle, final, interference, static = joint
    j = _lead(by[DAMPED])
    ov_u, cr_u, ts_u = _response(by[UNDAMPED], j)
    ov_d, cr_d, ts_d = _response(by[DAMPED], j)
    assert osc.verdict == "matches" and osc.ours == [pytest.approx(ov_u, rel=1e-5), cr_u]
    assert f"{ov_u:.3g} % past q_d" in osc.reason
    assert lead.verdict == "matches" and lead.ours[:2] == [pytest.approx(ov_d, rel=1e-5), cr_d]
    assert settle.verdict == "matches" and settle.ours[:2] == [pytest.approx(ts_d), pytest.approx(ts_u)]
    assert f"settles at {ts_d:.2f} s instead of {ts_u:.2f} s" in settle.reason
    assert final.verdict == "matches" and interference.verdict == "matches"
    over = [i for i in range(3) if i != j and _response(by[DAMPED], i)[0] > NO_OVERSHOOT_PCT]
    assert over, "no other joint overshoots at the headline b: this test's premise is gone"
    assert others.verdict == "differs"
    for i in over:
        assert f"joint {i + 1} " in others.reason and f"{_response(by[DAMPED], i)[0]:.3g} %" in others.reason
    assert static.verdict == NO_CLAIM and f"{_response(by[STATIC], j)[0]:.3g} %" in static.reason
    for c in checks:
        if "erratum 12" in c.reason or "erratum 13" in c.reason:
            assert "Cartesian reading" in c.reason, f"{c.what}: {c.reason}"


@pytest.mark.parametrize(
    "constant, value, fragment, after",
    [
        ("NO_OVERSHOOT_PCT", 0.05, "dynamic N, D_null", "differs"),  # joint 1 overshoots 0.12 % at b = 1
        ("OSCILLATION_CROSSINGS", 5, "D_null = 0:", "differs"),  # the undamped joint 1 crosses twice
        ("FINAL_ANGLE_TOL_DEG", 1e-5, "final joint angles", "differs"),  # the joints end 6e-4 deg away
        ("JOINT_NO_INTERFERENCE_REL", 1e-15, "dynamic N: TCP acceleration", "differs"),  # 8e-14
    ],
)
def test_joint_reading_named_tolerances_decide_the_checks(monkeypatch, constant, value, fragment, after):
    """Moving one named tolerance of sim/verdicts/nullspace.py past the runs' number flips its joint-reading
    check from "matches"; fails if the check compares with a literal or another constant."""
    runs = _cartesian_and_joint_runs()
    pick = [c for c in _joint_checks(_checks(runs)) if fragment in c.what]
    assert len(pick) == 1 and pick[0].verdict == "matches", [c.what for c in pick]
    monkeypatch.setattr(nullspace, constant, value)
    pick = [c for c in _joint_checks(_checks(runs)) if fragment in c.what]
    assert pick[0].verdict == after, pick[0].reason


def _osc_gap(dt: float) -> float:
    """Largest TCP distance (m) between the operational-space Task 16 runs with and without D_null, over
    every recorded row (as the Task 16 checks' task16_tcp_gaps measure it)."""
    a = run("task16_operational_space_damped", dt=dt).trajectory
    b = run("task16_operational_space_undamped", dt=dt).trajectory
    assert np.array_equal(a.t, b.t)
    return float(np.linalg.norm(a.pose[:, :2] - b.pose[:, :2], axis=1).max())


@pytest.mark.parametrize("dt", [2.5e-4, 1.25e-4])
def test_operational_space_control_keeps_the_tcp_within_1_mm_at_dt_up_to_a_quarter_ms(dt):
    """Issue 12 (the earlier simulator issue's 1 mm bound): on the Task 16 scenario, the TCP paths of
    operational_space_control with D_null = 5 I and 0 differ by less than TASK16_TCP_BOUND (1 mm) at
    dt <= 0.25 ms, the torque's hold over a step being all that couples them; at 1 ms the same runs part by
    more (the bound needs the small step). Fails if the law stops cancelling a velocity or friction term
    (the gap then no longer shrinks with dt) or the bound is loosened."""
    assert TASK16_TCP_BOUND == 1e-3
    gap = _osc_gap(dt)
    assert gap < TASK16_TCP_BOUND, f"dt = {dt * 1e3:g} ms: TCP gap {gap * 1e3:.3f} mm"
    assert _osc_gap(1e-3) > TASK16_TCP_BOUND, "at 1 ms the gap is already under 1 mm: the dt claim says nothing"
