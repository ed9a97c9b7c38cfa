"""The report's arm written as a URDF (robots/planar3.urdf) gives the same functions as its YAML.

Two independent derivations meet here: the planar Lagrangian route (derive/model.py, the checked-in
generated/python/arm3.py) and the spatial recursive route (derive/spatial/, generated from the URDF
into a temporary folder). The URDF puts the arm in the x-z plane with every axis along -y
(robots/planar3.urdf says why), so planar (x, y, phi) is spatial (x, z, -omega_y) and the joint
coordinates, M, C, g and every joint-space law are the same. The URDF's lengths are the doubles of
1/3, 1/6, 1/36: the two agree to rounding (1e-12 here, relative to each quantity's scale).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from derive.codegen.generate import generate
from derive.urdf import load_urdf

ROOT = Path(__file__).resolve().parents[1]
N_STATES = 200
TOL = 1e-12


def _module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    out = tmp_path_factory.mktemp("planar3_urdf")
    chain = load_urdf(ROOT / "robots" / "planar3.urdf", tip="tcp", name="arm3_urdf")
    generate(chain, out, force=True)
    spatial = _module(out / "python" / "arm3_urdf.py", "arm3_urdf")
    planar = _module(ROOT / "generated" / "python" / "arm3.py", "arm3_planar_reference")
    return planar, spatial


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(20261223)
    q, dq, ddq, tau = (rng.uniform(-np.pi, np.pi, (N_STATES, 3)) for _ in range(4))
    return q, dq, ddq, tau


def _close(got, want, what):
    scale = max(1.0, float(np.max(np.abs(want))))
    err = float(np.max(np.abs(np.asarray(got) - np.asarray(want))))
    assert err <= TOL * scale, f"{what}: URDF route differs from the YAML route by {err:.3e} (scale {scale:.3g})"


def test_dynamics_equal_the_planar_derivation(both, states):
    """M, C (the matrix), C dq, g, the momentum and the forward dynamics of the URDF arm equal the planar
    arm's at 200 seeded states (a wrong axis sign, frame or merged inertia changes them at 1e-1)."""
    planar, spatial = both
    q, dq, _, tau = states
    _close(spatial.mass_matrix(q), planar.mass_matrix(q), "M")
    _close(spatial.coriolis_matrix(q, dq), planar.coriolis_matrix(q, dq), "C")
    _close(spatial.coriolis_torque(q, dq), planar.coriolis_torque(q, dq), "C dq")
    _close(spatial.gravity_torque(q), planar.gravity_torque(q), "g")
    _close(spatial.momentum(q, dq), planar.momentum(q, dq), "M dq")
    _close(spatial.forward_dynamics(q, dq, tau), planar.forward_dynamics(q, dq, tau), "forward dynamics")


def test_inverse_dynamics_is_the_planar_model(both, states):
    """The spatial RNEA tau(q, dq, ddq) equals the planar M ddq + C dq + g (no planar RNEA exists: this
    is the Lagrangian model against the recursive one)."""
    planar, spatial = both
    q, dq, ddq, _ = states
    want = np.einsum("...ij,...j->...i", planar.mass_matrix(q), ddq) + planar.coriolis_torque(q, dq)
    _close(spatial.inverse_dynamics(q, dq, ddq), want + planar.gravity_torque(q), "RNEA")


def test_kinematics_map_to_the_plane(both, states):
    """The tool pose and Jacobian are the planar ones under (x, y, phi) = (x, z, -omega_y): position y is
    0, the tool's x axis is (cos phi, 0, sin phi), and the rows vy, omega_x, omega_z of J are 0."""
    planar, spatial = both
    q, dq, _, _ = states
    pose = planar.fk(q)
    position, rotation = spatial.fk(q)
    _close(position[..., [0, 2]], pose[..., :2], "tool position (x, z) vs (x, y)")
    _close(position[..., 1], np.zeros(N_STATES), "tool position y")
    _close(rotation[..., [0, 2], 0], np.stack([np.cos(pose[..., 2]), np.sin(pose[..., 2])], -1), "tool x axis")
    jac, jac_planar = spatial.jacobian(q), planar.jacobian(q)
    _close(jac[..., [0, 2], :], jac_planar[..., :2, :], "J translational rows")
    _close(-jac[..., 4, :], jac_planar[..., 2, :], "J rotational row")
    _close(jac[..., [1, 3, 5], :], np.zeros((N_STATES, 3, 3)), "J out-of-plane rows")
    jdot, jdot_planar = spatial.jacobian_dot(q, dq), planar.jacobian_dot(q, dq)
    _close(jdot[..., [0, 2], :], jdot_planar[..., :2, :], "Jdot translational rows")
    _close(-jdot[..., 4, :], jdot_planar[..., 2, :], "Jdot rotational row")


def test_joint_laws_and_observer_equal_the_planar_ones(both, states):
    """Joint PD + g and one observer step (C^T dq from Mdot dq - C dq on the spatial side, from the
    Christoffel matrix on the planar side) agree."""
    planar, spatial = both
    q, dq, _, tau = states
    rng = np.random.default_rng(7)
    q_d = rng.uniform(-1, 1, (N_STATES, 3))
    k_p = np.broadcast_to(np.diag([30.0, 20.0, 10.0]), (N_STATES, 3, 3))
    k_d = np.broadcast_to(np.diag([3.0, 2.0, 1.0]), (N_STATES, 3, 3))
    _close(spatial.joint_pd(q, dq, q_d, k_p, k_d), planar.joint_pd(q, dq, q_d, k_p, k_d), "joint PD")
    sigma, tau_hat = rng.uniform(-1, 1, (2, N_STATES, 3))
    k_i = np.broadcast_to(np.eye(3) * 50.0, (N_STATES, 3, 3))
    got = spatial.observer_step(q, dq, tau, k_i, 1e-3, sigma, tau_hat)
    want = planar.observer_step(q, dq, tau, k_i, 1e-3, sigma, tau_hat)
    for g, w, what in zip(got, want, ("sigma", "tau_hat")):
        _close(g, w, f"observer step {what}")
