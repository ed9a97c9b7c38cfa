"""The excitation designer (ident/excitation.py): a finite Fourier series per joint within angle, speed
and torque limits, optimised for the condition number of the stacked base regressor.

Oracles independent of the designer's own path: the torque is recomputed with the generated numpy
module's torque_regressor times derive.regressor's exact theta (the designer uses the C
mass_coriolis_gravity), the condition number with the numpy module's base_torque_regressor and
numpy.linalg.cond, and the derivatives with finite differences of q.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from armgen.modules import import_generated
from derive.regressor import parameter_vector
from derive.robot import load_robot
from ident.excitation import DesignError, Excitation, ExcitationError, design, random_start

ROOT = Path(__file__).resolve().parents[1]
ARM3 = ROOT / "robots" / "planar3.yaml"


@cache
def robot():
    return load_robot(ARM3)


@cache
def numpy_module():
    return import_generated(ROOT / "generated" / "python" / "arm3.py", "generated_arm3_numpy_ident")


@cache
def designed() -> Excitation:
    """The design for planar3 (seed 0) minimising the raw condition number (criterion "cond")."""
    return design(robot(), seed=0, criterion="cond")


@cache
def small(seed: int) -> Excitation:
    """A quick design (3 harmonics, 4 random starts) for the determinism checks."""
    return design(robot(), harmonics=3, samples=60, starts=4, maxiter=60, seed=seed)


def torque(q, dq, ddq) -> np.ndarray:
    theta = np.array([float(v) for v in parameter_vector(robot())])
    return numpy_module().torque_regressor(q, dq, ddq) @ theta


@cache
def scaled_small() -> Excitation:
    """A quick design minimising the column-normalised condition number (it uses most of the range)."""
    return design(robot(), harmonics=3, samples=60, starts=4, maxiter=60, seed=1, criterion="scaled")


TIGHT_TORQUE = {"torque": [12.0, 5.0, 1.2]}  # N m, below the static |g(0)| = [44, 20, 4.9]: the torque bounds


@pytest.mark.parametrize("which", ["default_design", "scaled_design", "random_start", "random_start_torque_bound"])
def test_limits_hold_on_a_grid_fifty_times_finer_than_the_check_grid(which):
    """|q - q0|, |dq| and the nominal torque |M ddq + c + g + fv dq| stay within the limits on
    80 021 points of one period (the designer checks 16 x samples); the torque from the numpy
    regressor, not the designer's C terms. A random start is scaled until a limit is touched (to
    within 2e-3; with TIGHT_TORQUE the torque's), so between-sample overshoot, or a torque missing a
    term, would show there. Fails if a limit is only enforced on the optimiser's samples, or not at
    all, or the designer's torque is not the model's."""
    e = {
        "default_design": designed,
        "scaled_design": scaled_small,
        "random_start": lambda: random_start(robot()),
        "random_start_torque_bound": lambda: random_start(robot(), harmonics=3, samples=60, limits=TIGHT_TORQUE),
    }[which]()
    t = np.linspace(0.0, e.period, 80_021)
    q, dq, ddq = e.evaluate(t)
    tau = torque(q, dq, ddq)
    used = []
    for name, value, limit in (
        ("angle", np.abs(q - e.q0), e.limits.angle),
        ("speed", np.abs(dq), e.limits.speed),
        ("torque", np.abs(tau), e.limits.torque),
    ):
        worst = (value / limit).max(axis=0)
        assert np.all(worst <= 1.0), f"{name}: max |value| / limit per joint {worst}"
        used.append(worst.max())
    if which.startswith("random_start"):
        assert max(used) > 1 - 2e-3, f"the random start does not reach its limits: {used}"
    if which == "random_start_torque_bound":
        assert used[2] > 1 - 2e-3, f"the torque limit is not the one reached: {used}"
        return
    # the defaults: pi/2 rad, 2 rad/s, 1.5 |g(0)| (the arm stretched horizontally), q0 hanging
    g0 = np.abs(numpy_module().gravity_torque(np.zeros(3)))
    assert np.allclose(e.limits.torque, 1.5 * g0, rtol=1e-12), (e.limits.torque, g0)
    assert np.array_equal(e.limits.speed, [2.0] * 3) and np.array_equal(e.limits.angle, [math.pi / 2] * 3)
    assert np.array_equal(e.q0, [-math.pi / 2, 0.0, 0.0]), e.q0


def test_velocity_and_acceleration_are_the_derivatives_of_the_angles():
    """dq and ddq equal central differences of q and dq (step 1e-4 s: truncation ~1e-8) at 200 times
    over two periods; fails if a harmonic's factor k w_f or a sign is wrong in either derivative."""
    e = designed()
    t = np.linspace(0.0, 2 * e.period, 200)
    h = 1e-4
    q_plus, dq_plus, _ = e.evaluate(t + h)
    q_minus, dq_minus, _ = e.evaluate(t - h)
    _, dq, ddq = e.evaluate(t)
    assert np.abs((q_plus - q_minus) / (2 * h) - dq).max() < 1e-6 * max(1.0, np.abs(dq).max())
    assert np.abs((dq_plus - dq_minus) / (2 * h) - ddq).max() < 1e-6 * max(1.0, np.abs(ddq).max())
    # periodic, and q0 is the mean over a period
    q0, _, _ = e.evaluate(e.grid(400))
    assert np.allclose(q0.mean(axis=0), e.q0, atol=1e-12), (q0.mean(axis=0), e.q0)
    assert np.allclose(e.evaluate([0.0])[0], e.evaluate([e.period])[0], atol=1e-12)


def test_the_optimum_beats_random_starts_and_its_reported_condition_number_is_recomputed():
    """The optimised condition number is below the best seeded random start it began from and below
    five other random series scaled to the limits; the reported number equals numpy.linalg.cond of the
    numpy module's stacked base regressor on the reported grid. Fails if the optimiser does not
    improve the start or the report is of another matrix."""
    e = designed()
    q, dq, ddq = e.evaluate(e.grid())
    yb = numpy_module().base_torque_regressor(q, dq, ddq).reshape(-1, 15)
    assert math.isclose(np.linalg.cond(yb), e.condition_number, rel_tol=1e-9), (np.linalg.cond(yb), e)
    scaled = yb / np.linalg.norm(yb, axis=0)
    assert math.isclose(np.linalg.cond(scaled), e.scaled_condition_number, rel_tol=1e-9)
    randoms = [random_start(robot(), seed=s, criterion="cond").condition_number for s in range(100, 105)]
    assert e.condition_number < 0.5 * e.start_condition_number, (e.condition_number, e.start_condition_number)
    assert e.condition_number < 0.5 * min(randoms), (e.condition_number, randoms)


def test_the_scaled_criterion_improves_the_scaled_condition_number():
    """criterion="scaled" minimises the condition number of the column-normalised regressor: below
    that of random series within the same limits. Fails if the criterion is ignored."""
    e = scaled_small()
    assert e.criterion == "scaled"
    randoms = [
        random_start(robot(), harmonics=3, samples=60, seed=s, criterion="scaled").scaled_condition_number
        for s in range(3)
    ]
    assert e.scaled_condition_number < min(randoms), (e.scaled_condition_number, randoms)


def test_same_seed_same_coefficients_other_seed_other_ones():
    """Two designs with seed 3 have bit-identical coefficients and condition numbers; seed 4 differs.
    Fails if anything unseeded (a global RNG, time) enters the design."""
    a, b = small(3), design(robot(), harmonics=3, samples=60, starts=4, maxiter=60, seed=3)
    assert np.array_equal(a.a, b.a) and np.array_equal(a.b, b.b), "same seed, different coefficients"
    assert a.condition_number == b.condition_number
    c = small(4)
    assert not np.array_equal(a.a, c.a), "another seed gave the same coefficients"


def test_save_and_load_reproduce_the_trajectory_bit_for_bit(tmp_path):
    """A saved excitation loads back with equal coefficients, limits and numbers, and evaluates to
    the same bits; the file is written atomically (no temporary left beside it)."""
    e = small(3)
    path = tmp_path / "excitation.yaml"
    e.save(path)
    back = Excitation.load(path)
    for name in ("q0", "a", "b"):
        assert np.array_equal(getattr(e, name), getattr(back, name)), name
    for name in ("angle", "speed", "torque"):
        assert np.array_equal(getattr(e.limits, name), getattr(back.limits, name)), name
    for name in ("robot", "base_frequency", "samples", "seed", "criterion", "condition_number"):
        assert getattr(e, name) == getattr(back, name), name
    assert back.start_condition_number == e.start_condition_number
    t = np.linspace(0, 3 * e.period, 777)
    assert all(np.array_equal(x, y) for x, y in zip(e.evaluate(t), back.evaluate(t)))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["excitation.yaml"]


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _set(text: str, key: str, value: str) -> str:
    """The line `key: ...` replaced by `key: value`."""
    lines = text.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
    lines[i] = f"{key}: {value}"
    return "\n".join(lines) + "\n"


def _drop_row(text: str, key: str) -> str:
    """The first row under `key:` removed."""
    lines = text.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
    return "\n".join(lines[: i + 1] + lines[i + 2 :]) + "\n"


BAD = [
    ("missing key", lambda s: _replace(s, "seed: 3\n", ""), "seed: missing"),
    ("unknown key", lambda s: s + "extra: 1\n", "extra: unknown key"),
    ("format", lambda s: _set(s, "format", "2"), "format: expected 1"),
    ("joint rows", lambda s: _drop_row(s, "a"), "a: expected 3 rows"),
    (
        "row length",
        lambda s: _replace(s, "b:  # rad/s, one row per joint\n  - [", "b:\n  - [1.0, "),
        "b[0]: expected 3",
    ),
    ("text number", lambda s: _replace(s, "q0: [", "q0: [abc, "), "q0: expected 3 numbers"),
    (
        "nan",
        lambda s: _set(s, "q0", "[.nan, 0.0, 0.0]"),
        "q0[0]: must be finite",
    ),
    ("frequency", lambda s: _set(s, "base_frequency", "0"), "base_frequency: must be > 0"),
    (
        "limit",
        lambda s: _set(s, "  speed", "[-1.0, 2.0, 2.0]"),
        "limits.speed[0]: must be > 0",
    ),
    ("joints", lambda s: _set(s, "joints", "4"), "q0: expected 4 numbers"),
    ("criterion", lambda s: _set(s, "criterion", "best"), "criterion: expected one of"),
    ("empty", lambda s: "", "<file>: empty file"),
    ("not a mapping", lambda s: "- 1\n", "<file>: expected a mapping"),
    ("yaml", lambda s: "a: [1,\n", "<file>: invalid YAML"),
]


@pytest.mark.parametrize("case, edit, expected", BAD, ids=[b[0] for b in BAD])
def test_a_bad_file_is_refused_in_one_line_naming_the_field(tmp_path, case, edit, expected):
    """Each corruption of a saved file is refused with one line 'FILE: FIELD: PROBLEM' naming the
    field; fails if a bad file loads or the message spans lines or names another field."""
    path = tmp_path / "excitation.yaml"
    small(3).save(path)
    path.write_text(edit(path.read_text(encoding="utf-8")), encoding="utf-8")
    with pytest.raises(ExcitationError) as info:
        Excitation.load(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: "), message
    assert expected in message, message


def test_bad_design_arguments_are_refused():
    """harmonics 0, a non-positive frequency, a negative limit, a q0 of the wrong size and an unknown
    criterion are refused before any optimisation, in one line."""
    for kwargs, text in (
        ({"harmonics": 0}, "harmonics"),
        ({"base_frequency": -1.0}, "base_frequency"),
        ({"limits": {"speed": -1.0}}, "limits.speed"),
        ({"limits": {"torgue": 1.0}}, "unknown key"),
        ({"q0": [0.0, 0.0]}, "q0"),
        ({"criterion": "best"}, "criterion"),
    ):
        with pytest.raises(DesignError, match=text):
            design(robot(), **kwargs)
