"""The simulator's observer is exactly the generated observer on the loop's own signals.

sim/csrc/sim_loop.c calls the generated C `observer_init` at t_0 and then
`observer_step(y_k, tau_{k-1})`: the measurement at t_k with the torque held
over [t_k-1, t_k] (sim/README.md). Replaying the generated numpy module (a
code path separate from the C the loop runs) on the recorded measurements and
applied torques with that pairing must give the recorded tau_hat to rounding.
A loop that feeds tau_k, the true state instead of the measurement, another
gain or dt, or skips a step differs by far more (tau_k for tau_{k-1}: 0.15 N m
on the wall run), which the physics tolerances of test_sim_contact_observer
do not see.
"""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import numpy_module, run, worst

from sim.run import robot_parameters

# Both sides evaluate the same expressions in double; the loop's joint trig is
# shifted from libm's by <= 3 x 2^-53 (stage_trig.h), and the observer
# contracts, so the two agree to ~1e-14 N m (measured 5e-15 on |tau_hat| <= 8.8).
TOLERANCE_NM = 1e-9


def replay_observer(r) -> np.ndarray:
    """tau_hat at every step from the generated numpy observer: init on y_0, then step on (y_k, tau_{k-1})."""
    module, tr = numpy_module(), r.trajectory
    n, p = tr.dof, robot_parameters(r.scenario)
    params = module.Params(
        length=tuple(p[:n]),
        mass=tuple(p[n : 2 * n]),
        com=tuple(p[2 * n : 3 * n]),
        inertia=tuple(p[3 * n : 4 * n]),
        gravity=float(p[4 * n]),
    )
    sigma, tau_hat = module.observer_init(tr.q_meas[0], tr.dq_meas[0], params=params)
    out = [tau_hat]
    for k in range(1, tr.t.size):
        sigma, tau_hat = module.observer_step(
            tr.q_meas[k], tr.dq_meas[k], tr.tau[k - 1], r.gains.K_I, r.scenario.dt, sigma, tau_hat, params=params
        )
        out.append(tau_hat)
    return np.array(out)


@pytest.mark.parametrize("name", ["task10_observer_wall", "task11_observer_noise"])
def test_loop_tau_hat_is_the_generated_observer_replayed_on_y_k_and_tau_k_minus_1(name):
    """Wall contact (task10) and measurement noise on q and dq (task11, where y_k != state):
    the recorded tau_hat equals the replay to 1e-9 N m at every step. Measured on mutated
    loops: tau_k instead of tau_{k-1} misses by 0.15 N m (task10) and 0.14 (task11); the true
    state instead of the measurement by 2.5 N m (task11)."""
    r = run(name)
    tr = r.trajectory
    assert np.abs(tr.tau_hat).max() > 1.0, "the observer never saw the contact: nothing to compare"
    if r.scenario.noise is not None:
        assert np.abs(tr.q_meas - tr.q).max() > 1e-3, "noise run without measurement noise"
    expected = replay_observer(r)
    err = float(np.abs(tr.tau_hat - expected).max())
    assert err <= TOLERANCE_NM, worst("loop tau_hat vs replay", tr.tau_hat, expected, tr.t)
