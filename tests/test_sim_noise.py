"""Measurement noise: Simulink band-limited white noise semantics (held
N(0, P/Ts) samples), seeded and reproducible, and it reaches the loop only
through the measurement."""

from __future__ import annotations

import numpy as np
from sim_helpers import run

from sim.noise import measurement_noise
from sim.scenario import Noise, NoiseChannel

DT = 1e-3


def _noise(seed=23341, p_q=1e-4, p_dq=1e-7, ts=0.1, n=3):
    return Noise(seed=seed, q=NoiseChannel(np.full(n, p_q), ts), dq=NoiseChannel(np.full(n, p_dq), ts))


def test_samples_are_held_for_the_sample_time_and_change_at_its_multiples():
    q = measurement_noise(_noise(), 3, 1000, DT)["q"]
    assert q.shape == (1001, 3), q.shape
    blocks = q[:1000].reshape(10, 100, 3)
    spread = np.abs(blocks - blocks[:, :1, :]).max()
    assert spread == 0.0, f"a sample changes within its 0.1 s hold by {spread}"
    jumps = np.nonzero(np.any(np.diff(q, axis=0) != 0, axis=1))[0] + 1
    assert np.array_equal(jumps, np.arange(100, 1001, 100)), f"sample changes at steps {jumps}"


def test_sample_variance_is_power_over_sample_time():
    ts, power = 0.01, 1e-4
    noise = Noise(seed=7, q=NoiseChannel(np.full(3, power), ts), dq=None)
    q = measurement_noise(noise, 3, 200_000, DT)["q"]
    samples = q[::10]  # one value per hold
    var = samples.var(axis=0)
    expected = power / ts
    # 20001 samples per joint: the sample variance's relative std is sqrt(2/N) = 1 %; allow 5 sigma.
    rel = np.abs(var / expected - 1)
    assert rel.max() < 5 * np.sqrt(2 / samples.shape[0]), f"variance {var} vs P/Ts = {expected}"
    assert np.abs(samples.mean(axis=0)).max() < 5 * np.sqrt(expected / samples.shape[0]), samples.mean(axis=0)


def test_same_seed_reproduces_and_another_seed_differs():
    a = measurement_noise(_noise(seed=23341), 3, 500, DT)
    b = measurement_noise(_noise(seed=23341), 3, 500, DT)
    c = measurement_noise(_noise(seed=23342), 3, 500, DT)
    assert np.array_equal(a["q"], b["q"]) and np.array_equal(a["dq"], b["dq"])
    assert not np.array_equal(a["q"], c["q"]), "a different seed gave the same samples"


def test_q_stream_does_not_depend_on_whether_dq_noise_is_present():
    both = measurement_noise(_noise(), 3, 500, DT)["q"]
    only_q = measurement_noise(Noise(seed=23341, q=NoiseChannel(np.full(3, 1e-4), 0.1), dq=None), 3, 500, DT)
    assert np.array_equal(both, only_q["q"]) and only_q["dq"] is None


def test_noise_enters_only_the_measurement_of_the_loop():
    """Task 11 run: the measured signals equal state + the drawn samples exactly."""
    r = run("task11_observer_noise", duration=1.0)
    tr, sc = r.trajectory, r.scenario
    drawn = measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt)
    assert np.allclose(tr.q_meas - tr.q, drawn["q"], rtol=0, atol=1e-15), "q_meas - q is not the noise"
    assert np.allclose(tr.dq_meas - tr.dq, drawn["dq"], rtol=0, atol=1e-15), "dq_meas - dq is not the noise"
    assert np.abs(drawn["q"]).max() > 0.01, "Task 11's q noise (std 0.032 rad) is missing"
