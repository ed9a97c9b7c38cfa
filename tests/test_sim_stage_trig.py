"""The loop's joint trig and its two model builds (sim/csrc/stage_trig.h, sim_loop.c).

- The RK4 stage trig (sin/cos of y = x + d from sin x, cos x by a Taylor
  shift, |d| <= 1/32) against libm's sin(y), cos(y) over a seeded sweep of
  275,000 angles (|x| up to 1e6, |d| from 1e-12 to 1/32): at most 2 ulp of
  the result where |result| >= 2^-5 (measured: 2.0), and at most 2^-53
  absolute everywhere (measured: 1.0 x 2^-53; near a zero of sin the ulp of
  the result is tiny, the absolute error is what the model sees).
- Beyond the bound, and for NaN/Inf, it is libm itself (bit for bit, NaN out).
- The state's trig, shifted from step to step between libm anchors (every 8
  steps), stays within 7 x 2^-53 absolute after 7 shifts (measured: 3.0).
- A run with the robot file's parameters uses the folded build and agrees
  with the parameter build to 1e-12 rad; perturbed parameters select the
  parameter build (identical to forcing it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sim_helpers

from sim import native
from sim.gains import resolve
from sim.model import generated_model
from sim.noise import measurement_noise
from sim.run import loop_config

ROBOT = "arm3"
SEED = 20261213
TAYLOR_MAX = 1.0 / 32.0
MAX_ULP = 2.0  # where |result| >= 2^-5
MAX_ABS = 2.0**-53  # everywhere

pytestmark = pytest.mark.skipif(not native.is_available(ROBOT), reason="build/sim/libsim_arm3.so not built")


def libm(f, values: np.ndarray) -> np.ndarray:
    """The C library's sin/cos (what the loop calls), NaN for NaN/Inf as in C."""
    return np.array([f(v) if math.isfinite(v) else math.nan for v in values])


def stage_trig(x: np.ndarray, y: np.ndarray):
    nat = native.load(ROBOT)
    ffi = nat.ffi
    sin_x, cos_x = libm(math.sin, x), libm(math.cos, x)
    sin_y, cos_y = np.empty_like(x), np.empty_like(x)
    buf = lambda a: ffi.from_buffer("double[]", a)  # noqa: E731
    nat.lib.sim_stage_trig(x.size, buf(sin_x), buf(cos_x), buf(x), buf(y), buf(sin_y), buf(cos_y))
    return sin_y, cos_y


def sweep():
    rng = np.random.default_rng(SEED)
    n = 200_000
    x = np.concatenate([rng.uniform(-np.pi, np.pi, n), rng.uniform(-1e3, 1e3, n // 4), rng.uniform(-1e6, 1e6, n // 4)])
    m = x.size
    magnitude = np.where(
        rng.random(m) < 0.5, rng.uniform(0, TAYLOR_MAX, m), 10.0 ** rng.uniform(-12, np.log10(TAYLOR_MAX), m)
    )
    return x, x + magnitude * rng.choice([-1.0, 1.0], m)


def test_stage_trig_is_within_2_ulp_of_libm_and_2_pow_minus_53_absolute():
    x, y = sweep()
    sin_y, cos_y = stage_trig(x, y)
    for name, got, ref in (("sin", sin_y, libm(math.sin, y)), ("cos", cos_y, libm(math.cos, y))):
        err = np.abs(got - ref)
        ulps = err / np.spacing(np.abs(ref))
        large = np.abs(ref) >= 2.0**-5
        i = int(np.argmax(np.where(large, ulps, 0)))
        assert ulps[i] <= MAX_ULP, (
            f"{name}(y) at x = {x[i]!r}, y = {y[i]!r}: stage trig {got[i]!r}, libm {ref[i]!r} "
            f"({ulps[i]:.1f} ulp > {MAX_ULP})"
        )
        k = int(np.argmax(err))
        assert err[k] <= MAX_ABS, (
            f"{name}(y) at x = {x[k]!r}, y = {y[k]!r}: stage trig {got[k]!r}, libm {ref[k]!r} "
            f"(absolute error {err[k] / 2**-53:.2f} x 2^-53)"
        )


def test_stage_trig_beyond_the_taylor_bound_and_for_nonfinite_angles_is_libm():
    rng = np.random.default_rng(SEED + 1)
    x = rng.uniform(-4.0, 4.0, 2000)
    d = rng.uniform(TAYLOR_MAX * 1.0001, 1.0, 2000) * rng.choice([-1.0, 1.0], 2000)
    y = x + d
    y[:4] = [np.nan, np.inf, -np.inf, 1.0]
    x[3] = np.inf  # d = -inf fails the bound: libm on y itself
    sin_y, cos_y = stage_trig(x, y)
    for name, got, ref in (("sin", sin_y, libm(math.sin, y)), ("cos", cos_y, libm(math.cos, y))):
        same = (got == ref) | (np.isnan(got) & np.isnan(ref))
        i = int(np.argmin(same))
        assert same.all(), f"{name}(y) at x = {x[i]!r}, y = {y[i]!r}: got {got[i]!r}, expected {ref[i]!r}"


def _config(name: str, steps: int):
    sc = sim_helpers.inline_scenario({**sim_helpers.scenario_data(name), "duration": steps * 1e-3}, name)
    cfg = loop_config(
        sc, resolve(sc, generated_model(sc.robot)), measurement_noise(sc.noise, sc.dof, sc.n_steps, sc.dt)
    )
    return sc, cfg


@pytest.mark.parametrize("name", ["task10_observer_wall", "task11_observer_noise"])
def test_robot_file_parameters_run_the_folded_build_within_1e_12_rad_of_the_parameter_build(name):
    sc, cfg = _config(name, 3000)
    folded = native.run(ROBOT, cfg, sc.q0, sc.dq0, sc.n_steps)
    params = native.run(ROBOT, {**cfg, "params_from_struct": 1}, sc.q0, sc.dq0, sc.n_steps)
    for key, tol in (("q", 1e-12), ("dq", 1e-10), ("tau", 1e-9), ("tau_hat", 1e-9)):
        diff = np.abs(folded[key] - params[key])
        k, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
        assert diff[k, j] <= tol, (
            f"{name}: {key}[{k}, {j}] is {folded[key][k, j]!r} with the folded build, "
            f"{params[key][k, j]!r} with the parameter build (> {tol:g})"
        )
    assert np.any(folded["q"] != params["q"]), "the runs are bit-identical: the folded build was not used"


def test_perturbed_parameters_run_the_parameter_build():
    sc, cfg = _config("task10_observer_wall", 2000)
    p = np.array(cfg["params"], dtype=np.float64)
    p[sc.dof + 1] *= 1.1  # mass of link 2
    perturbed = native.run(ROBOT, {**cfg, "params": p}, sc.q0, sc.dq0, sc.n_steps)
    forced = native.run(ROBOT, {**cfg, "params": p, "params_from_struct": 1}, sc.q0, sc.dq0, sc.n_steps)
    default = native.run(ROBOT, cfg, sc.q0, sc.dq0, sc.n_steps)
    assert np.array_equal(perturbed["q"], forced["q"]), "perturbed parameters did not select the parameter build"
    assert np.max(np.abs(perturbed["q"] - default["q"])) > 1e-6, "a 10 % heavier link 2 did not change the run"


ANCHOR_STEPS = 8  # SIM_TRIG_ANCHOR_STEPS in sim_loop.c: at most 7 shifts between libm calls


def test_state_trig_shifted_between_libm_anchors_stays_within_7_times_2_pow_minus_53():
    """The loop shifts the state's trig from step to step and calls libm every
    ANCHOR_STEPS steps: 7 chained shifts (steps of dt |dq| up to 1 ms x 30 rad/s)
    stay within 7 x 2^-53 absolute of libm at the final angle."""
    rng = np.random.default_rng(SEED + 2)
    count = 50_000
    x = np.concatenate([rng.uniform(-np.pi, np.pi, count - count // 5), rng.uniform(-1e3, 1e3, count // 5)])
    sin_x, cos_x = libm(math.sin, x), libm(math.cos, x)
    nat = native.load(ROBOT)
    buf = lambda a: nat.ffi.from_buffer("double[]", a)  # noqa: E731
    shifts = ANCHOR_STEPS - 1
    for _ in range(shifts):
        y = x + 1e-3 * rng.uniform(-30.0, 30.0, count)
        sin_y, cos_y = np.empty(count), np.empty(count)
        nat.lib.sim_stage_trig(count, buf(sin_x), buf(cos_x), buf(x), buf(y), buf(sin_y), buf(cos_y))
        x, sin_x, cos_x = y, sin_y, cos_y
    for name, got, ref in (("sin", sin_x, libm(math.sin, x)), ("cos", cos_x, libm(math.cos, x))):
        err = np.abs(got - ref)
        k = int(np.argmax(err))
        assert err[k] <= shifts * MAX_ABS, (
            f"{name} after {shifts} shifts at x = {x[k]!r}: {got[k]!r}, libm {ref[k]!r} "
            f"(absolute error {err[k] / 2**-53:.2f} x 2^-53 > {shifts})"
        )
