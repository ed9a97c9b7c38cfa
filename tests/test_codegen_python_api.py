"""The Python targets' calling conventions: defaults, batching, warnings,
errors; numpy and the C bindings behave the same."""

from __future__ import annotations

import warnings

import codegen_helpers as h
import numpy as np
import pytest


@pytest.fixture(scope="module")
def targets(tmp_path_factory):
    return h.TargetSet(h.ARM3, h.GENERATED, tmp_path_factory.mktemp("arm3_api_builds"))


@pytest.fixture(params=["numpy", "bindings"])
def api(request, targets):
    return targets.numpy if request.param == "numpy" else targets.bindings


def test_mass_matrix_and_coriolis_matrix_need_only_the_state(api):
    q, dq = np.array([0.3, -0.7, 1.1]), np.array([0.5, -1.0, 2.0])
    m = api.mass_matrix(q)
    c = api.coriolis_matrix(q, dq)
    assert m.shape == (3, 3) and c.shape == (3, 3)
    assert np.allclose(m, m.T, rtol=0, atol=1e-15), f"M not symmetric: {m}"
    assert np.all(np.linalg.eigvalsh(m) > 0), f"M not positive definite: {np.linalg.eigvalsh(m)}"


def test_a_batch_gives_the_same_rows_as_single_calls(api):
    rng = np.random.default_rng(5)
    q, dq = rng.uniform(-3, 3, (7, 3)), rng.uniform(-2, 2, (7, 3))
    batch = api.forward_dynamics(q, dq, np.zeros(3))  # tau broadcast over the batch
    assert batch.shape == (7, 3)
    for i in range(7):
        single = api.forward_dynamics(q[i], dq[i], np.zeros(3))
        assert np.array_equal(single, batch[i]), f"state {i}: batch row {batch[i]} != single call {single}"
    grid = api.gravity_torque(rng.uniform(-3, 3, (2, 4, 3)))
    assert grid.shape == (2, 4, 3), f"leading batch dimensions not kept: {grid.shape}"


def test_params_keyword_overrides_the_robot_file(api, targets):
    q = np.array([0.1, 0.2, 0.3])
    heavy = targets.numpy.DEFAULT_PARAMS._replace(mass=(6.0, 6.0, 6.0))
    ratio = api.gravity_torque(q, params=heavy) / api.gravity_torque(q)
    assert np.allclose(ratio, 2.0, rtol=1e-14), f"doubling every mass should double g(q); ratio {ratio}"


@pytest.mark.parametrize(
    "name, kwargs",
    [
        ("pseudo_inverse", {"lam": 0.0}),
        ("manipulability_gradient", {"eps": 0.0}),
        ("singularity_avoidance", {"k_s": 1.0, "m_threshold": 0.03, "eps": 0.0}),
    ],
)
def test_zero_regulariser_warns(api, name, kwargs):
    with pytest.warns(RuntimeWarning, match=f"{name}: .* = 0 removes the regularisation"), np.errstate(all="ignore"):
        getattr(api, name)(np.array([0.2, 0.0, 0.0]), **kwargs)


def test_regularisers_have_stated_defaults(api):
    q = np.array([0.2, 0.0, 0.0])  # stretched: singular
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pinv = api.pseudo_inverse(q)
        grad = api.manipulability_gradient(q)
    assert np.all(np.isfinite(pinv)) and np.all(np.isfinite(grad)), f"defaults not finite at q = {q}: {pinv} {grad}"
    explicit = api.pseudo_inverse(q, lam=1e-3)
    assert np.array_equal(pinv, explicit), "pseudo_inverse's default lam is not 1e-3"


def test_wrong_shape_names_function_argument_and_shape(api):
    with pytest.raises(ValueError, match=r"mass_matrix: q must have shape \(3,\) or \(\.\.\., 3\), got \(4,\)"):
        api.mass_matrix(np.zeros(4))
    with pytest.raises(ValueError, match=r"joint_pd: K_p must have shape \(3, 3\)"):
        api.joint_pd(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(9), np.zeros((3, 3)))


def test_observer_returns_the_updated_state(api):
    q, dq = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.2, -0.3])
    sigma, tau_hat = api.observer_init(q, dq)
    assert np.array_equal(sigma, api.momentum(q, dq)) and np.array_equal(tau_hat, np.zeros(3))
    sigma2, tau_hat2 = api.observer_step(q, dq, np.zeros(3), 10 * np.eye(3), 1e-3, sigma, tau_hat)
    assert sigma2.shape == (3,) and tau_hat2.shape == (3,)
    assert not np.array_equal(sigma2, sigma), "observer_step did not advance sigma"


def test_numpy_module_imports_no_sympy():
    proc = h.run(
        [
            h.ROOT / ".venv" / "bin" / "python",
            "-c",
            "import sys, runpy; runpy.run_path(sys.argv[1]); print('sympy' in sys.modules)",
            h.GENERATED / "python" / "arm3.py",
        ]
    )
    assert proc.stdout.strip() == "False", "generated/python/arm3.py imports sympy"


def test_bindings_make_one_c_call_per_batch(targets, monkeypatch):
    calls = []
    lib = targets.bindings.lib

    class Counting:
        def __getattr__(self, name):
            target = getattr(lib, name)

            def wrapper(*args):
                calls.append(name)
                return target(*args)

            return wrapper

    monkeypatch.setattr(targets.bindings, "lib", Counting())
    targets.bindings.mass_matrix(np.zeros((1000, 3)))
    assert calls == ["arm3_mass_matrix_batch"], f"C calls for one batch: {calls}"
