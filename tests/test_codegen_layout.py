"""Row-major layout, checked without the SymPy oracle: a transposed matrix in
any target breaks one of these facts.

- J[r*n + c] = d pose_r / d q_c (central finite differences of fk);
- joint_pd with K_p = E_ij (one 1 at row i, column j): tau - g = -q_j e_i;
- C(q, dq) dq equals the Coriolis torque M' dq - 1/2 d/dq (dq^T M dq) from
  finite differences of mass_matrix alone;
- Jt Jpinv = I (2 x 2) for a tiny lam at a regular configuration.
"""

from __future__ import annotations

import codegen_helpers as h
import numpy as np
import pytest

LAYOUT_TARGETS = ("numpy", "c_double", "bindings", "casadi")
STEP = 1e-6


@pytest.fixture(scope="session")
def arm3_targets(tmp_path_factory):
    return h.TargetSet(h.ARM3, h.GENERATED, tmp_path_factory.mktemp("arm3_layout_builds"))


def call(targets, target, name, **inputs):
    """One state: every input given without the batch dimension."""
    fn = next(f for f in targets.module.functions if f.name == name)
    batch = {k: np.asarray(v, dtype=np.float64)[None] for k, v in inputs.items()}
    return [out[0] for out in targets.evaluate(target, fn, batch, None)]


def regular_states(n, count=5, seed=3):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, n))
    q[:, 1:] = np.sign(q[:, 1:]) * np.clip(np.abs(q[:, 1:]), 0.4, np.pi - 0.4)  # away from q_i = 0, pi
    return q, rng.uniform(-2, 2, (count, n))


@pytest.mark.parametrize("target", LAYOUT_TARGETS)
def test_jacobian_entry_r_c_is_derivative_of_pose_r_by_q_c(arm3_targets, target):
    n = arm3_targets.module.n
    for q, _ in zip(*regular_states(n)):
        (jac,) = call(arm3_targets, target, "jacobian", q=q)
        for c in range(n):
            dq = np.zeros(n)
            dq[c] = STEP
            (plus,), (minus,) = call(arm3_targets, target, "fk", q=q + dq), call(arm3_targets, target, "fk", q=q - dq)
            column = (plus - minus) / (2 * STEP)
            assert np.allclose(jac[:, c], column, atol=1e-8), (
                f"{target}: jacobian column {c} is {jac[:, c]}, finite differences of fk give {column} (q = {q})"
            )


@pytest.mark.parametrize("target", LAYOUT_TARGETS)
def test_joint_pd_with_single_gain_entry_acts_on_that_row_only(arm3_targets, target):
    n = arm3_targets.module.n
    q, dq = regular_states(n, count=1)
    q, dq = q[0], dq[0]
    (g,) = call(arm3_targets, target, "gravity_torque", q=q)
    for i in range(n):
        for j in range(n):
            k_p = np.zeros((n, n))
            k_p[i, j] = 1.0
            (tau,) = call(arm3_targets, target, "joint_pd", q=q, dq=dq, q_d=np.zeros(n), K_p=k_p, K_d=np.zeros((n, n)))
            expected = g.copy()
            expected[i] -= q[j]
            assert np.allclose(tau, expected, rtol=0, atol=1e-12), (
                f"{target}: joint_pd with K_p[{i},{j}] = 1 gives tau - g = {tau - g}, expected -q[{j}] = {-q[j]} in row {i} only"
            )


@pytest.mark.parametrize("target", LAYOUT_TARGETS)
def test_coriolis_matrix_times_dq_is_the_torque_from_mass_matrix_derivatives(arm3_targets, target):
    n = arm3_targets.module.n
    for q, dq in zip(*regular_states(n)):
        (c_matrix,) = call(arm3_targets, target, "coriolis_matrix", q=q, dq=dq)
        dm = []
        for k in range(n):
            e = np.zeros(n)
            e[k] = STEP
            (plus,), (minus,) = (
                call(arm3_targets, target, "mass_matrix", q=q + e),
                call(arm3_targets, target, "mass_matrix", q=q - e),
            )
            dm.append((plus - minus) / (2 * STEP))
        m_dot = sum(dm[k] * dq[k] for k in range(n))
        expected = m_dot @ dq - 0.5 * np.array([dq @ dm[k] @ dq for k in range(n)])
        got = c_matrix @ dq
        assert np.allclose(got, expected, atol=1e-7), (
            f"{target}: C dq = {got}, M' dq - 1/2 dq^T dM/dq dq = {expected} (q = {q}, dq = {dq})"
        )
        (c_torque,) = call(arm3_targets, target, "coriolis_torque", q=q, dq=dq)
        assert np.allclose(c_torque, got, rtol=1e-12, atol=1e-12), f"{target}: coriolis_torque {c_torque} != C dq {got}"


@pytest.mark.parametrize("target", LAYOUT_TARGETS)
def test_translational_jacobian_times_pseudo_inverse_is_identity(arm3_targets, target):
    n = arm3_targets.module.n
    for q, _ in zip(*regular_states(n)):
        (jac,) = call(arm3_targets, target, "jacobian", q=q)
        (pinv,) = call(arm3_targets, target, "pseudo_inverse", q=q, lam=np.array(1e-7))
        assert pinv.shape == (n, 2), f"{target}: pseudo_inverse shape {pinv.shape}, expected ({n}, 2)"
        product = jac[:2] @ pinv
        assert np.allclose(product, np.eye(2), atol=1e-9), f"{target}: Jt Jpinv = {product.tolist()} (q = {q})"
