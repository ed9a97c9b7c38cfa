"""The sampled damping check needs no list of controllers: for a law it does not know, each gain's
damping is read off the generated function itself, -d tau/d dq at dq = 0 (sim/gains.law_damping_terms).

Oracle: for every law the check writes out by hand (K_d, J^T D J, J^T Lambda D J, N D_null with the law's
own projector, sim/gains.damping_terms), the generic terms are the same matrices, gain by gain, at the
scenario's q0 and at seeded configurations. A wrong sign, a transposed term, a gain attributed to the
wrong field or the wrong projector differs here.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from sim.gains import damping_terms, law_damping_terms, resolve
from sim.model import generated_model
from sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = [
    "task05_pd_well_damped.yaml",
    "task09_impedance_critically_damped.yaml",
    "task16_with_nullspace_damping.yaml",
    "task16_with_static_nullspace_damping.yaml",
    "task16_operational_space_damped.yaml",
    "task17_with_singularity_avoidance.yaml",
]


@pytest.mark.parametrize("name", SCENARIOS)
def test_generic_damping_terms_are_the_written_out_ones(name):
    sc = load_scenario(ROOT / "sim" / "scenarios" / name)
    model = generated_model(sc.robot)
    gains = resolve(sc, model)
    if gains.friction is None:
        gains_b = replace(
            gains, friction=sc.joint_damping if sc.controller.friction is None else sc.controller.friction
        )
    else:
        gains_b = gains
    rng = np.random.default_rng(sum(map(ord, name)))
    points = [np.asarray(sc.q0)] + [rng.uniform(-np.pi, np.pi, sc.dof) for _ in range(4)]
    for q in points:
        written = {t.field: t.matrix for t in damping_terms(sc, model, gains, q)}
        generic = {t.field: t.matrix for t in law_damping_terms(model, gains_b, q)}
        assert set(generic) == set(written), (name, q)
        for field, matrix in written.items():
            scale = max(1.0, float(np.max(np.abs(matrix))))
            np.testing.assert_allclose(generic[field], matrix, rtol=0, atol=1e-9 * scale, err_msg=f"{name} {field}")
