"""Issue 12's corrected readings of Tasks 5-10 on the report's own runs (each a few ms to 50 ms in the C
loop): Task 5's torque spikes, Task 6's torque over Task 5's window and its "possible instability",
Task 7's per-joint overshoot and the coupled modes behind it, Task 8's det J left open by the
self-motion, Task 9's mislabelled damping, Task 10's contact time and the gains it depends on. Each test
recomputes the verdict's numbers by a second route (the generated numpy module, scipy's ODE solver, a
closed form) and checks the verdict kind the reading calls for."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
from sim_helpers import numpy_module, run

from sim import analysis
from sim.model import generated_model
from sim.verdicts import cartesian, joint, observer, response
from sim.verdicts.check import DEPENDS_ON_GAINS, UNDETERMINED
from sim.verdicts.summary import Context

TASK5 = ("task05_pd_overdamped", "task05_pd_underdamped", "task05_pd_well_damped")
TASK7 = ("task07_sqrt_damping_zeta_0_2", "task07_sqrt_damping_zeta_1_0", "task07_sqrt_damping_zeta_1_8")
TASK9 = ("task09_impedance_critically_damped", "task09_impedance_oscillatory", "task09_impedance_overdamped")
TASK10 = ("task10_observer_wall", "task10_observer_no_wall", "task10_observer_wall_gains_8_20")


def _checks(fn, runs, context_runs=()):
    every = {r.scenario.name: r for r in (*runs, *context_runs)}
    return fn(runs, Context(every, generated_model))


def _one(checks, fragment):
    found = [c for c in checks if fragment in c.what]
    assert len(found) == 1, f"{len(found)} checks mention {fragment!r}: {[c.what for c in checks]}"
    return found[0]


def _rms(tau):
    return float(np.sqrt(np.mean(tau**2)))


# ------------------------------------------------------------------------------------------- Task 5


def test_task5_over_damped_spikes_are_lower_than_the_under_damped_runs():
    """The over-damped run's peak |tau| (209 N m) is below the under-damped run's (431 N m): the report's
    'lower torque spikes' holds; ours are the runs' peaks, recomputed. Fails if the check compares other
    runs or states typed numbers."""
    runs = [run(n) for n in TASK5]
    c = _one(_checks(joint.task_5, runs), "peak |tau|")
    peaks = {r.scenario.name: float(np.abs(r.trajectory.tau).max()) for r in runs}
    assert c.ours == {k: pytest.approx(v, rel=1e-5) for k, v in peaks.items()}
    assert peaks[TASK5[0]] < peaks[TASK5[1]] and c.verdict == "matches"
    assert f"peak {peaks[TASK5[0]]:.4g} N m" in c.reason and f"{peaks[TASK5[1]]:.4g} N m" in c.reason


# ------------------------------------------------------------------------------------------- Task 6


@pytest.fixture(scope="module")
def task6():
    task5 = [run(n) for n in TASK5]
    checks = _checks(joint.task_6, [run("task06_pd_without_gravity_compensation")], task5)
    return checks, task5


def test_task6_torque_over_task5s_window_rms_lower_peak_higher(task6):
    """Over Task 5's 10 s, for every Task 5 gain set, the rms torque without gravity compensation is lower
    (21.6 vs 24.0 N m for the well-damped gains) and the peak higher (667.6 vs 653.7 N m). The uncompensated
    runs are simulated here independently (joint_pd_uncompensated, Task 5's files) and cut at 10 s. The rms
    check differs (the 'average effort' reading fails), the peak check matches. Fails if the window is
    Task 6's 20 s, if rms and peak are merged, or a gain set is left out."""
    checks, task5 = task6
    rms, peak = _one(checks, "rms torque"), _one(checks, "peak |tau|")
    for r in task5:
        label = f"K_p = {r.gains.K_p[0, 0]:g} I, K_d = {r.gains.K_d[0, 0]:g} I"
        if r.scenario.name == joint.WELL_DAMPED_RUN:
            tr = run("task06_pd_without_gravity_compensation").trajectory
        else:
            tr = run(r.scenario.name, controller={"type": "joint_pd_uncompensated"}).trajectory
        w = tr.t <= r.trajectory.t[-1] + 1e-9
        assert rms.ours[label] == [
            pytest.approx(_rms(tr.tau[w]), rel=1e-5),
            pytest.approx(_rms(r.trajectory.tau), rel=1e-5),
        ]
        assert peak.ours[label][0] == pytest.approx(float(np.abs(tr.tau[w]).max()), rel=1e-5)
        assert rms.ours[label][0] < rms.ours[label][1] and peak.ours[label][0] > peak.ours[label][1]
    assert (rms.verdict, peak.verdict) == ("differs", "matches")
    assert rms.ours["K_p = 150 I, K_d = 100 I"] == [pytest.approx(21.64, abs=0.01), pytest.approx(24.00, abs=0.01)]
    assert peak.ours["K_p = 150 I, K_d = 100 I"] == [pytest.approx(667.6, abs=0.1), pytest.approx(653.7, abs=0.1)]
    assert "'increases torque demands' does not hold" in rms.reason and peak.reason.endswith("holds")


def _upright_gravity_hessian(robot):
    """d^2 V / dq^2 of the stretched upright arm (q = [90, 0, 0] deg), in closed form: link k's centre of mass
    is at height sum_{j<k} l_j sin(theta_j) + c_k sin(theta_k) (theta_j = q_1 + ... + q_j), so at theta = 90 deg
    H_ab = -g sum_k m_k sum_{max(a,b) <= j <= k} r_jk, r_jk = l_j (j < k), c_k (j = k)."""
    links, g = robot.links, float(robot.gravity)
    n = len(links)
    h = np.zeros((n, n))
    for a in range(n):
        for b in range(n):
            for k in range(max(a, b), n):
                arm = sum(float(links[j].length) for j in range(max(a, b), k)) + float(links[k].com)
                h[a, b] -= g * float(links[k].mass) * arm
    return h


def test_task6_possible_instability_depends_on_the_gains(task6):
    """The largest gravity destiffening of arm3 is -lambda_min of the upright arm's potential Hessian (closed
    form: 55.9 N m/rad), at q = [90, 0, 0] deg; Task 5's K_p = 50 I is below it, 100 I and 150 I above; every
    uncompensated run rests with K_p + dg/dq positive definite. Verdict 'depends on the gains'. Fails if the
    destiffening, its posture or the reading differ."""
    checks, _ = task6
    c = _one(checks, "possible instability")
    hess = _upright_gravity_hessian(run(TASK5[0]).scenario.robot)
    k_crit = -float(np.linalg.eigvalsh(hess)[0])
    assert c.ours["largest_destiffening"] == pytest.approx(k_crit, rel=1e-6)
    assert c.ours["at_q_deg"] == [90.0, 0.0, 0.0]
    assert all(m > 0 for m in c.ours["rest_margins"]) and c.verdict == DEPENDS_ON_GAINS
    assert f"at most {k_crit:.3g} N m/rad" in c.reason and "50 I could be unstable" in c.reason


# ------------------------------------------------------------------------------------------- Task 7


@pytest.fixture(scope="module")
def task7():
    runs = [run(n) for n in TASK7]
    return runs, _checks(joint.task_7, runs)


def _linear_overshoot(r, b):
    """Joint overshoots (%) of M(q_d) d'' + (K_d + b I) d' + K_p d = 0 from d = q0 - q_d, by scipy's RK45 (not
    the verdict's matrix exponential), with M from the generated numpy module."""
    mass = numpy_module().mass_matrix(r.gains.q_d)
    n = mass.shape[0]
    minv = np.linalg.inv(mass)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ r.gains.K_p, -minv @ (r.gains.K_d + b * np.eye(n))]])
    t = np.linspace(0.0, r.trajectory.t[-1], 15001)
    x0 = np.concatenate([r.scenario.q0 - r.gains.q_d, np.zeros(n)])
    sol = scipy.integrate.solve_ivp(lambda _, x: a @ x, (0, t[-1]), x0, t_eval=t, rtol=1e-10, atol=1e-12)
    step = r.gains.q_d - r.scenario.q0
    return 100.0 * np.maximum(0.0, (sol.y[:n].T * np.sign(step)).max(axis=0)) / np.abs(step)


def test_task7_critically_and_over_damped_designs_overshoot_in_joint_2(task7):
    """zeta = 1.0 and 1.8: joint 2 overshoots 23.9 and 25.1 % (the run), 29.3 and 27.1 % linearised with the
    plant's b = 1, 42.4 and 32.4 % without it; both the class check and the overshoot check differ, zeta = 0.2
    matches. Ours recomputed from the trajectories and by scipy's ODE solver. Fails if the lenient
    one-crossing rule lets them pass, or a joint's overshoot comes from elsewhere."""
    runs, checks = task7
    for r in runs:
        c = _one(checks, f"{r.scenario.name}: overshoot per joint")
        step = r.gains.q_d - r.scenario.q0
        ours = 100.0 * np.maximum(0, ((r.trajectory.q - r.gains.q_d) * np.sign(step)).max(axis=0)) / np.abs(step)
        assert c.ours["run"] == pytest.approx(ours, abs=1e-4)
        assert c.ours["linearised"] == pytest.approx(_linear_overshoot(r, 1.0), abs=0.2)
        assert c.ours["linearised_without_friction"] == pytest.approx(_linear_overshoot(r, 0.0), abs=0.2)
        damped = "zeta_0_2" not in r.scenario.name
        assert c.verdict == ("differs" if damped else "matches")
        cls = next(x for x in checks if x.what.startswith(f"{r.scenario.name}: ") and "crossings" in x.what)
        assert cls.verdict == c.verdict
        if damped:
            assert ours.argmax() == 1 and ours[1] > 20.0
            assert f"joint 2 overshoots by {ours[1]:.3g} % of its step" in c.reason
            assert "coupled joints overshoot under a design the report calls" in c.reason


def test_task7_modes_are_damped_as_designed_and_joint_2_is_their_sum(task7):
    """The modes of M(q_d), K_p, K_d each have the design's zeta (erratum 7; M(q_d) = M(q0) here), and
    joint 2's modal parts sum to its initial error q0 - q_d; the slowest mode's part has the other sign
    (it carries the joint past q_d). Fails if the modal split or the damping ratios are wrong."""
    runs, _ = task7
    for r in runs:
        mass = numpy_module().mass_matrix(r.gains.q_d)
        delta0 = r.scenario.q0 - r.gains.q_d
        w, zeta, parts = joint.modes(mass, r.gains.K_p, r.gains.K_d, delta0)
        zeta_design = r.scenario.report["stated"]["zeta"]
        assert zeta == pytest.approx([zeta_design] * 3, rel=1e-9)
        assert parts.sum(axis=1) == pytest.approx(delta0, abs=1e-12)
        assert np.sign(parts[1, np.argmin(w)]) == -np.sign(delta0[1])


def test_no_overshoot_bound_decides_the_damped_classes(monkeypatch, task7):
    """Raising response.NO_OVERSHOOT_PCT above the runs' 25.1 % lets zeta = 1.0 and 1.8 pass the class check
    again (one crossing each; 1.0 settles fastest, 1.8 later): the constant alone decides; fails if the class
    check ignores it or keeps a literal."""
    runs, _ = task7
    before = response.classify(runs, response.joint_metric, joint.JOINT_KINDS)
    assert [c.verdict for c in before] == ["matches", "differs", "differs"]
    monkeypatch.setattr(response, "NO_OVERSHOOT_PCT", 30.0)
    after = response.classify(runs, response.joint_metric, joint.JOINT_KINDS)
    assert [c.verdict for c in after] == ["matches"] * 3


# ------------------------------------------------------------------------------------------- Task 8


def test_task8_reachable_det_is_undetermined_by_the_task(monkeypatch):
    """At rest on the reachable target det J depends on the plant friction: at b in TASK8_FRICTION_SWEEP it
    takes both signs; on the self-motion manifold it spans [-l1 l2, l1 l2] (the wrist reaches
    |w| = sqrt(l1^2 + l2^2), where sin q2 = +-1); the report's -0.1103 lies inside: 'undetermined by the
    task'. Each det is recomputed from an independent run at that b with the numpy module's J. With a
    stated det outside the range the verdict is 'differs'. Fails if the sweep or the range is typed."""
    reach = run("task08_impedance_reachable")
    links = reach.scenario.robot.links
    l1l2 = float(links[0].length * links[1].length)
    monkeypatch.setattr(cartesian, "TASK8_FRICTION_SWEEP", (0.0, 1.0, 2.0))
    c = _one(_checks(cartesian.task_8, [reach]), "det J")
    assert c.verdict == UNDETERMINED and c.report == -0.1103
    for b in (0.0, 1.0, 2.0):
        q_end = run("task08_impedance_reachable", joint_damping=[b] * 3).trajectory.q[-1]
        assert c.ours["det_at_b"][f"{b:g}"] == pytest.approx(np.linalg.det(numpy_module().jacobian(q_end)), abs=1e-6)
    dets = list(c.ours["det_at_b"].values())
    assert min(dets) < 0 < max(dets)
    assert c.ours["on_target"] == [pytest.approx(-l1l2, abs=1e-5), pytest.approx(l1l2, abs=1e-5)]
    assert "at b = 2" in c.reason and f"[{-l1l2:.4f}, {l1l2:.4f}]" in c.reason
    reach.scenario.report["stated"]["det_jacobian"] = -0.2
    try:
        assert _one(_checks(cartesian.task_8, [reach]), "det J").verdict == "differs"
    finally:
        reach.scenario.report["stated"]["det_jacobian"] = -0.1103


# ------------------------------------------------------------------------------------------- Task 9


@pytest.fixture(scope="module")
def task9():
    runs = [run(n) for n in TASK9]
    return runs, _checks(cartesian.task_9, runs)


def test_task9_critically_damped_set_is_more_damped_than_the_over_damped_one(task9):
    """The TCP damping ratios D / (2 sqrt(K mu)), mu the eigenvalues of (J M^-1 J^T)^-1 from the numpy module
    over the task's postures: (40, 50) spans 1.3-4.2, (8, 20) 1.2-3.8, their ratio at every posture 1.118;
    the 'critically damped' check differs and says the report mislabels the two; the 'over-damped' one
    matches. Fails if the ratios, the labels' reading or the stated factor differ."""
    runs, checks = task9
    m = numpy_module()
    q = np.concatenate([r.trajectory.q[:: cartesian.POSTURE_STRIDE] for r in runs])
    jt = m.jacobian(q)[:, :2, :]
    lam = np.linalg.inv(jt @ np.linalg.solve(m.mass_matrix(q), np.transpose(jt, (0, 2, 1))))
    mu = np.linalg.eigvalsh(lam)
    for r in runs:
        k, d = r.gains.K[0, 0], r.gains.D[0, 0]
        zeta = d / (2 * np.sqrt(k * mu))
        c = _one(checks, f"{r.scenario.name}: linearised TCP damping")
        assert c.ours == [pytest.approx(zeta.min(), rel=1e-5), pytest.approx(zeta.max(), rel=1e-5)]
    crit, over = _one(checks, f"{TASK9[0]}: linearised"), _one(checks, f"{TASK9[2]}: linearised")
    assert crit.ours[0] > over.ours[0] > 1.0 and crit.ours[1] > over.ours[1]
    assert (crit.verdict, over.verdict) == ("differs", "matches")
    ratio = (50 / np.sqrt(40)) / (20 / np.sqrt(8))
    assert f"= {ratio:.3g} times that set's" in crit.reason and "the report mislabels the two" in crit.reason


def test_task9_critical_band_decides(monkeypatch, task9):
    """Widening CRITICAL_ZETA_BAND past the 'critically damped' set's smallest ratio (1.34) lets it match;
    fails if the check keeps a literal band."""
    runs, _ = task9
    monkeypatch.setattr(cartesian, "CRITICAL_ZETA_BAND", 0.5)
    assert _one(_checks(cartesian.task_9, runs), f"{TASK9[0]}: linearised").verdict == "matches"


# ------------------------------------------------------------------------------------------ Task 10


def test_task10_contact_time_depends_on_the_unstated_gains():
    """With the headline gains (40, 50) the TCP reaches the wall at 1.28 s, with Task 9's (8, 20) at 2.63 s,
    0.16 s from the report's 2.47047 s (within CONTACT_TIME_NEAR_FRACTION): both contact checks say
    'depends on the gains' and name both times, recomputed from the penetration. Fails if the alternative
    run is not read or a time is typed."""
    runs = [run(n) for n in TASK10]
    checks = _checks(observer.task_10, runs)
    head = next(c for c in checks if c.what == "contact time (s)")
    alt = _one(checks, f"({TASK10[2]})")
    t_head, t_alt = (float(r.trajectory.t[np.nonzero(r.trajectory.penetration > 0)[0][0]]) for r in (runs[0], runs[2]))
    assert (head.ours, alt.ours) == (pytest.approx(t_head), pytest.approx(t_alt))
    assert abs(t_alt - 2.47047) < 0.2 < abs(t_head - 2.47047)
    assert head.verdict == alt.verdict == DEPENDS_ON_GAINS
    assert f"reaches the wall at {t_head:.3g} s" in head.reason and f"at {t_alt:.3g} s" in head.reason
    assert analysis.contact_time(runs[2].trajectory) == pytest.approx(t_alt)
