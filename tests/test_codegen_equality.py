"""Every generated function, in every target, equals the derivation's SymPy
expression at 200 seeded states (30-digit oracle): 1e-12 relative in double,
1e-5 in float. Targets with a parameter struct or keyword get perturbed robot
parameters (so a folded constant leaking into them shows); folded builds get
the robot file's values.
"""

from __future__ import annotations

import codegen_helpers as h
import pytest

ARM3_FUNCTIONS = [fn.name for fn in h.module_spec(h.ARM3).functions]


@pytest.fixture(scope="session")
def arm3_targets(tmp_path_factory):
    return h.TargetSet(h.ARM3, h.GENERATED, tmp_path_factory.mktemp("arm3_builds"))


@pytest.mark.parametrize("target", h.TARGETS)
@pytest.mark.parametrize("name", ARM3_FUNCTIONS)
def test_arm3_function_equals_sympy_expression_at_200_states(arm3_targets, target, name):
    h.check_target(arm3_targets, h.ARM3, target, name)


@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("name", ARM3_FUNCTIONS)
def test_equality_check_rejects_ten_times_the_tolerance(real, name):
    """The comparison used above is not vacuous: an error of 10 x rtol in one
    entry of every state is reported (so the rounding bound cannot hide it)."""
    fn, inputs, params, expected = h.reference(h.ARM3, name, folded=False)
    rtol = h.RTOL_FLOAT if real == "float" else h.RTOL_DOUBLE
    got = []
    for r in expected.values:
        flat = r.reshape(r.shape[0], -1).copy()
        norms = h.np.max(h.np.abs(flat), axis=1)
        flat[:, -1] += 10 * rtol * h.np.where(norms > 0, norms, 1.0)
        got.append(flat.reshape(r.shape))
    with pytest.raises(AssertionError, match=f"{name} output"):
        h.assert_matches("perturbed", fn, got, expected, inputs, rtol, real)
