"""The simulator runs spatial URDF arms (issue 14): the generated C loop (sim/csrc/sim_loop.c built with
-DSIM_SPATIAL) on the Panda (7 joints, redundant) and the UR5 (6 joints).

The scenarios are sim/scenarios/spatial/*.yaml, run through `python -m sim run` (sim.__main__.main) and
the Python API behind it (sim.scenario.load_scenario, sim.run.simulate). The UR5's generated code is
found or generated into the simulator's cache (sim/api.py: `python -m derive` with the chain's flags),
as a user's run would; the Panda's is the session's spatial bank folder (tests/spatial_helpers.py, the
same chain, generated once for the dynamics and control tests too), given as `--generated` and
`generated=`, the route of a user who generated it. Each loop is built once (the model at -O0:
sim/build.py). Every run is deterministic (fixed q0, dq0, gains; no noise), so every bound below is a
fixed margin over a measured value, stated in each test.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.__main__ import main as sim_main
from sim.model import generated_model
from sim.run import simulate
from sim.scenario import EXAMPLE_ROBOTS, ScenarioError, load_scenario, parse_scenario
from sim.trajectory import read_csv

ROOT = Path(__file__).resolve().parents[1]
SPATIAL = ROOT / "sim" / "scenarios" / "spatial"

pytestmark = pytest.mark.skipif(
    not EXAMPLE_ROBOTS.is_dir(), reason=f"{EXAMPLE_ROBOTS} is not installed (example-robot-data, the test extra)"
)


def _raw(name: str) -> dict:
    return yaml.safe_load((SPATIAL / f"{name}.yaml").read_text(encoding="utf-8"))


# The arm whose generated code comes from the session's spatial bank (the others: the sim's own cache).
BANK_ARM = "panda"


@pytest.fixture(scope="module")
def generated(spatial_bank):
    """generated(scenario name) -> the folder to pass as --generated / generated= (None: the sim's cache)."""
    return lambda name: spatial_bank.arm(BANK_ARM).folder if name.startswith(f"{BANK_ARM}_") else None


@pytest.fixture(scope="module")
def variant(generated):
    def make(name: str, **changes) -> object:
        """The shipped scenario `name` with top-level keys (or controller keys, as controller=...) changed."""
        data = _raw(name)
        for key, value in changes.items():
            if key == "controller" and isinstance(value, dict) and value.get("type") != "none":
                data["controller"] = {**data["controller"], **value}
            else:
                data[key] = value
        return parse_scenario(data, SPATIAL / f"{name}.yaml", generated(name))

    return make


@pytest.fixture(scope="module")
def runs(generated):
    """Each shipped scenario simulated once (Python API), each arm generated once."""
    cache: dict = {}

    def get(name: str):
        if name not in cache:
            scenario = load_scenario(SPATIAL / f"{name}.yaml", generated(name))
            cache[name] = (scenario, simulate(scenario))
        return cache[name]

    return get


def _model(scenario):
    return generated_model(scenario.robot, scenario.generated)


def _pose_errors(model, q, x_d, r_d) -> tuple[np.ndarray, np.ndarray]:
    """(|position error|, |e_o|) per row of q, e = pose_error(q, x_d, R_d) of the generated code."""
    rows = np.atleast_2d(q)
    e = np.asarray(model.pose_error(rows, np.tile(x_d, (len(rows), 1)), np.tile(r_d, (len(rows), 1, 1))))
    return np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_gravity_compensation_holds_and_without_it_the_arm_falls(arm, tmp_path, runs, variant, generated):
    """gravity_compensation (tau = g(q), the generated function) holds the arm at rest: over 2 s, read
    from the CSV `python -m sim run` writes, no joint moves more than 1e-6 rad (measured: 0 on both arms:
    the plant's g is the same generated code, so only rounding is left; the CSV resolves 1e-10 rad).
    The same start with controller none falls: some joint is more than 0.1 rad away at 2 s (measured
    6.9 rad on the Panda, 13.9 on the UR5). A failure of the first means the loop's plant and its law disagree (parameters in the
    wrong layout, the folded build differing, a wrong sign of gravity); of the second, that the plant
    feels no gravity, so the first proves nothing."""
    name = f"{arm}_gravity_compensation"
    folder = generated(name)
    given = [] if folder is None else ["--generated", str(folder)]
    assert sim_main(["run", str(SPATIAL / f"{name}.yaml"), "--out", str(tmp_path / "run"), *given]) == 0
    csv = read_csv(tmp_path / "run" / "trajectory.csv")
    scenario, _ = runs(name)
    n = scenario.dof
    q = np.column_stack([csv[f"q{i + 1}"] for i in range(n)])
    assert csv["t"][-1] == pytest.approx(2.0)
    assert {"z", "R33", "wz"} <= set(csv), "a spatial run's CSV has the 3-D pose and twist columns"
    held = float(np.max(np.abs(q - scenario.q0)))
    assert held <= 1e-6, f"{arm}: gravity compensation let a joint move {held:.3g} rad in 2 s"
    fall = simulate(variant(name, controller={"type": "none"})).trajectory
    fell = float(np.max(np.abs(fall.q[-1] - scenario.q0)))
    assert fell > 0.1, f"{arm}: without gravity compensation the arm moved only {fell:.3g} rad in 2 s"


@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_cartesian_impedance_reaches_a_nearby_pose(arm, runs):
    """cartesian_impedance drives the tool from q0 to x_d, R_d = FK(q_d) (Panda: 37 mm and 12 degrees
    away, UR5: 68 mm and 11 degrees): at the end of the run (Panda 3 s, UR5 5 s) the pose error of
    pose_error (position, and e_o = 1/2 vee(R R_d^T - R_d R^T)) is below 2e-4 m and 2e-4 rad (measured:
    Panda 2.6e-5 m, 2.9e-5 rad, where its undamped self-motion keeps a small residue; UR5 3.9e-6 m,
    6.0e-6 rad, still converging on its slow wrist mode). A failure means the 6-row task reaches the loop wrong
    (x_d, R_d or the 6 x 6 gains in the wrong layout, R_d transposed) or the law does not converge."""
    scenario, run = runs(f"{arm}_cartesian_impedance")
    model, gains, tr = _model(scenario), run.gains, run.trajectory
    start_p, start_o = _pose_errors(model, tr.q[0], gains.x_d, gains.R_d)
    assert start_p[0] > 0.01 or start_o[0] > 0.1, "the target must be a real move away from the start"
    pos, ori = _pose_errors(model, tr.q[-1], gains.x_d, gains.R_d)
    assert pos[0] < 2e-4 and ori[0] < 2e-4, f"{arm}: at the end the pose error is {pos[0]:.3g} m, {ori[0]:.3g} rad"
    # The recorded pose columns are the generated fk at the plant's state.
    position, rotation = model.fk(tr.q[-1])
    np.testing.assert_allclose(tr.pose[-1, :3], position, atol=1e-15)
    np.testing.assert_allclose(tr.rotation[-1], np.asarray(rotation).reshape(3, 3), atol=1e-15)


def _self_motion(scenario, run):
    model, tr = _model(scenario), run.trajectory
    p0, r0 = model.fk(scenario.q0)
    pos, ori = _pose_errors(model, tr.q, np.asarray(p0), np.asarray(r0).reshape(3, 3))
    speed = np.linalg.norm(tr.dq, axis=1)
    return pos, ori, speed, tr


def test_operational_space_nullspace_damping_removes_the_self_motion_and_holds_the_pose(runs, variant):
    """On the Panda, operational_space_control holding the start pose, starting with a self-motion
    (dq0 = 0.5 v, v the null right singular vector of the generated 6 x 7 jacobian at q0): with
    D_null = 5 I the tool pose stays within 1e-5 m and 1e-4 rad of the start over 3 s (measured 1.1e-7 m,
    3.9e-6 rad) while the joint speed decays below 1e-3 of its start by 2 s (measured 6e-7 of it). With
    D_null = 0 the same start keeps more than half its speed at 2 s (measured 94 %). A failure means the
    nullspace damping does not reach the loop (or damps the task), or the law does not decouple the tool
    from the self-motion; the D_null = 0 run shows the decay is D_null's, not the plant's friction."""
    scenario, run = runs("panda_operational_space_nullspace")
    model = _model(scenario)
    jac = np.asarray(model.jacobian(scenario.q0))
    assert np.max(np.abs(jac @ scenario.dq0)) < 1e-12, "dq0 must be a self-motion: J(q0) dq0 = 0"
    assert np.linalg.norm(scenario.dq0) == pytest.approx(0.5)
    pos, ori, speed, tr = _self_motion(scenario, run)
    at_2s = int(np.argmin(np.abs(tr.t - 2.0)))
    assert pos.max() < 1e-5 and ori.max() < 1e-4, f"the pose moved {pos.max():.3g} m, {ori.max():.3g} rad"
    assert speed[at_2s] < 1e-3 * speed[0], f"the self-motion kept {speed[at_2s] / speed[0]:.3g} of its speed"
    free = variant("panda_operational_space_nullspace", controller={"D_null": 0})
    _, _, speed0, _ = _self_motion(free, simulate(free))
    assert speed0[at_2s] > 0.5 * speed0[0], f"with D_null = 0 only {speed0[at_2s] / speed0[0]:.3g} of it is left"


def _numpy_module(scenario):
    """The arm's generated numpy module (python/<name>.py of the folder the loop was built from)."""
    from sim.api import generated_folder

    path = generated_folder(scenario.robot, scenario.generated) / "python" / f"{scenario.robot.name}.py"
    spec = importlib.util.spec_from_file_location(f"_test_sim_spatial_{scenario.robot.name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_loop_matches_an_independent_closed_loop_pinocchio_aba_rk4(runs):
    """The Panda's Cartesian-impedance run integrated independently in the test: the law from the
    generated numpy module (cartesian_impedance, numpy's own sin/cos), held over each step, the plant
    from Pinocchio's ABA on the same URDF (fingers locked by buildReducedModel) with the joint friction
    -D dq, classic RK4 at the same dt. Over the 3 s the loop's angles stay within 1e-11 rad of it
    (measured 2.2e-14). A failure means the loop's plant (forward dynamics, its stage trig, friction,
    RK4 stages) or its controller call (argument order, R_d's layout, the torque hold) is not that."""
    pin = pytest.importorskip("pinocchio")
    scenario, run = runs("panda_cartesian_impedance")
    law = _numpy_module(scenario)
    full = pin.buildModelFromUrdf(str(scenario.robot_path))
    locked = [full.getJointId(j) for j in scenario.robot.locked]
    model = pin.buildReducedModel(full, locked, pin.neutral(full))
    assert list(model.names)[1:] == [j.name for j in scenario.robot.joints]
    data = model.createData()
    tr, dt, damping, g = run.trajectory, scenario.dt, scenario.joint_damping, run.gains

    def rate(q, dq, tau):
        return dq, pin.aba(model, data, q, dq, tau - damping * dq)

    q, dq = scenario.q0.copy(), scenario.dq0.copy()
    worst = 0.0
    for k in range(scenario.n_steps):
        tau = np.asarray(law.cartesian_impedance(q, dq, g.x_d, g.R_d, g.K, g.D))
        k1 = rate(q, dq, tau)
        k2 = rate(q + dt / 2 * k1[0], dq + dt / 2 * k1[1], tau)
        k3 = rate(q + dt / 2 * k2[0], dq + dt / 2 * k2[1], tau)
        k4 = rate(q + dt * k3[0], dq + dt * k3[1], tau)
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        dq = dq + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        worst = max(worst, float(np.max(np.abs(q - tr.q[k + 1]))))
    assert worst < 1e-11, f"the loop's angles and the independent closed loop part by {worst:.3g} rad"


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


DROP = "<drop this key>"
BAD = [
    ({"urdf": None}, "robot.urdf", "expected a file path"),
    ({"urdf": DROP}, "robot.urdf", "missing"),
    ({"tool": [0, 0, 1]}, "robot.tool", "unknown key"),
    ({"tip": "no_such_link"}, "robot", "tip: unknown link 'no_such_link'"),
    ({"lock": "panda_finger_joint1"}, "robot.lock", "expected a list of joint names"),
    ({"lock": []}, "robot", "joint[panda_finger_joint1]"),
    ({"gravity": -1}, "robot.gravity", ">= 0"),
]


@pytest.mark.parametrize(("change", "field", "problem"), BAD)
def test_a_bad_urdf_robot_is_refused_in_one_line_and_nothing_is_written(change, field, problem, tmp_path, capsys):
    """A scenario's URDF robot mapping is checked like every other field: `python -m sim run` exits 2 with
    one line `FILE: FIELD: PROBLEM` and writes nothing. A failure means a bad mapping reaches load_urdf or
    the derivation unexplained, or a half-run writes its folder."""
    data = _raw("panda_gravity_compensation")
    robot = dict(data["robot"])
    for key, value in change.items():
        if value == DROP:
            robot.pop(key)
        else:
            robot[key] = value
    data["robot"] = robot
    path, out = _write(tmp_path, data), tmp_path / "out"
    assert sim_main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"error: {path}: {field}: "), err
    assert problem in err, err
    assert not out.exists()


SPATIAL_BAD = [
    ({"wall": {"point": [0.5, 0], "normal": [-1, 0], "stiffness": 5e4, "damping": 300}}, "wall", "spatial"),
    ({"controller": {"x_d": [0.3, 0.2, 0.6]}}, "controller.x_d", "give exactly one of"),
    (
        {"controller": {"q_d": None, "x_d": [0.3, 0.2, 0.6], "R_d": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]}},
        "controller.R_d",
        "det",
    ),
    (
        {"controller": {"q_d": None, "x_d": [0.3, 0.2, 0.6], "R_d": [[1, 0, 0], [0, 1, 0.1], [0, 0, 1]]}},
        "controller.R_d",
        "not orthonormal",
    ),
    ({"controller": {"q_d": None, "x_d": [0.3, 0.2, 0.6]}}, "controller.R_d", "together with R_d"),
    ({"controller": {"K": [1, 2, 3]}}, "controller.K", "expected 6 numbers"),
]


@pytest.mark.parametrize(("change", "field", "problem"), SPATIAL_BAD)
def test_a_bad_spatial_task_is_refused_in_one_line(change, field, problem, runs, generated):
    """A spatial arm's task fields: the wall (planar only) is refused, and x_d [x, y, z] comes with a
    rotation R_d (orthonormal, det +1 to 1e-9) or a joint target alone; K is 6 x 6. Each problem is one
    ScenarioError line naming its field. A failure means a malformed task reaches the C loop."""
    runs("panda_cartesian_impedance")  # the arm's manifest (its controller table) is generated first
    data = _raw("panda_cartesian_impedance")
    for key, value in change.items():
        if key == "controller":
            data["controller"] = {k: v for k, v in {**data["controller"], **value}.items() if v is not None}
        else:
            data[key] = value
    with pytest.raises(ScenarioError) as err:
        parse_scenario(data, SPATIAL / "panda_cartesian_impedance.yaml", generated("panda_cartesian_impedance"))
    assert err.value.field == field and problem in err.value.problem, str(err.value)
    assert "\n" not in str(err.value)
