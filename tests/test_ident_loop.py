"""Issue 15's acceptance loop on hidden ground truth: a perturbed planar3 plant, identified from the nominal file.

The plant (masses, coms, inertias each scaled by a seeded factor in [0.7, 1.3], viscous friction changed,
Coulomb friction added) is a robot file in tmp_path that the identification never reads. It follows the
excitation designed on the nominal robot (ident.excitation.design) under computed torque on the nominal
model with Task 11's measurement noise (its scenario's noise block), for 120 s (ident.tracking.track).
`python -m ident fit` identifies from the nominal robot file and the log's MEASURED columns (q_meas,
dq_meas: the noisy signals the controller saw, which also drove its torque); the angles are fused with
the measured velocities (ident/signals.py fused_angles: the angle noise of 0.032 rad falls to ~0.001 rad).

Truth: theta_b = K theta_plant, theta_plant from the plant file with fc = the added Coulomb terms and
fo = 0. A true zero (the offsets fo) has no relative error; it is checked as a torque, against 1 % of that
joint's rms torque in the log (the scale every other torque term is judged on).

What the noise leaves (largest relative base-parameter error, fit on the first 80 % of the log, plants of
seeds 15 / 16 / 17; measured when this test was written): the excitation of the default "scaled" criterion,
120 s: torque path 0.30 / 0.85 / 0.72 %, momentum path 0.30 / 0.71 / 0.57 %; 60 s: 0.46 / 1.7 / 1.3 % and
0.55 / 0.88 / 2.0 %; the "cond" criterion's excitation, 60 s: 1.2 / 2.5 / 4.5 % and 2.7 / 6.5 / 9.7 %. The
worst parameters are joint 1's and 2's friction terms (small torques beside joint 1's gravity torque, whose
error the angle noise sets). Without the noise every path is exact to rounding (the noise-free test).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from derive.robot import load_robot
from ident import cli, excitation, tracking
from ident.fit import identification
from ident.log import joint_columns, write_columns, write_log
from ident.physical import prior_theta
from sim.model import GeneratedModel
from sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
NOMINAL = ROOT / "robots" / "planar3.yaml"
TASK11 = ROOT / "sim" / "scenarios" / "task11_observer_noise.yaml"
DURATION = 120.0  # s: twelve excitation periods (module doc: what shorter logs give)


def perturbed_plant(folder: Path, seed: int = 15) -> tuple[Path, np.ndarray]:
    """A planar3 plant file with seeded +-30 % rigid-body changes and new damping; and its Coulomb terms."""
    nominal = load_robot(NOMINAL)
    rng = np.random.default_rng(seed)
    factor = rng.uniform(0.7, 1.3, (nominal.dof, 3))
    damping = rng.uniform(0.5, 1.5, nominal.dof)
    coulomb = rng.uniform(0.2, 0.6, nominal.dof)
    lines = ["name: arm3", "gravity: 9.81", "links:"]
    for i, link in enumerate(nominal.links):
        lines.append(
            f'  - {{length: "1/3", mass: {float(link.mass) * float(factor[i, 0])!r}, '
            f"com: {float(link.com) * float(factor[i, 1])!r}, inertia: {float(link.inertia) * float(factor[i, 2])!r}, "
            f"damping: {float(damping[i])!r}}}"
        )
    path = folder / "plant.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path, coulomb


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ident_loop")
    plant_file, coulomb = perturbed_plant(tmp)
    nominal, plant = load_robot(NOMINAL), load_robot(plant_file)
    ex = excitation.design(nominal, seed=0)
    noise = load_scenario(TASK11).noise
    run = tracking.track(plant, ex, nominal=nominal, duration=DURATION, coulomb=coulomb, noise=noise)
    log = tmp / "log.csv"
    write_log(run, log, plant.name)
    model = GeneratedModel(nominal)
    info = identification(model)
    theta = prior_theta(plant)
    theta[3 * plant.dof + 1 :: 3] = coulomb
    return {
        "tmp": tmp,
        "plant": plant,
        "nominal": nominal,
        "coulomb": coulomb,
        "run": run,
        "log": log,
        "info": info,
        "theta": theta,
        "theta_b": info.K @ theta,
    }


def _fit(loop, out: Path, *extra) -> dict:
    code = cli.main(["fit", "--robot", str(NOMINAL), "--log", str(loop["log"]), "--out", str(out), *extra])
    assert code == 0
    return json.loads((out / "fit.json").read_text(encoding="utf-8"))


def _errors(loop, doc) -> tuple[float, float]:
    """(max relative error over the non-zero base parameters, max |error| / rms(tau_i) over the true zeros)."""
    got = np.array([p["value"] for p in doc["base_parameters"]])
    true = loop["theta_b"]
    nonzero = true != 0
    rel = np.abs(got[nonzero] / true[nonzero] - 1).max()
    names = loop["info"].base_names
    rms_tau = np.sqrt(np.mean(loop["run"].tau ** 2, axis=0))
    zero = [(abs(got[k]), rms_tau[int(names[k][2:]) - 1]) for k in np.flatnonzero(~nonzero)]
    return float(rel), max(e / scale for e, scale in zero)


def test_the_torque_path_recovers_the_hidden_base_parameters_within_1_percent(loop):
    """Every base parameter of the perturbed plant within 1 % from the noisy measured columns (the offsets,
    truly 0, within 1 % of the joint's rms torque); a regressor column or K entry wrong, ddq paired with
    the wrong torque sample, the stick samples kept (Coulomb friction chatters there), or the raw noisy
    angles instead of the fused ones (--fusion 0: 70-120 % off) moves some parameter by more."""
    doc = _fit(loop, loop["tmp"] / "fit_torque")
    rel, zero = _errors(loop, doc)
    print(
        f"torque path: max relative error {rel:.2e}, offsets {zero:.2e} of rms tau, cond {doc['condition_number']:.4g}"
    )
    assert rel < 0.01 and zero < 0.01
    assert doc["robot"] == "arm3" and doc["log_robot"] == "arm3" and doc["columns"]["q"] == "q_meas"
    assert doc["signals"]["q"].startswith("fused")
    assert doc["validation"]["rms_pct"] < 2
    raw, _ = _errors(loop, _fit(loop, loop["tmp"] / "fit_torque_raw", "--fusion", "0"))
    print(f"torque path from the raw measured angles: max relative error {raw:.2e}")
    assert raw > 0.1  # the noise is large enough that the fusion is what meets the 1 %


def test_the_momentum_path_recovers_them_within_2_percent(loop):
    """The q-and-dq-only path (window integrals of the momentum regressor) within 2 %, from the same measured
    columns (offsets within 2 % of the rms torque): a wrong Y_p or Y_h, or a torque integral that is not the
    held torque's, fails."""
    doc = _fit(loop, loop["tmp"] / "fit_momentum", "--path", "momentum")
    rel, zero = _errors(loop, doc)
    print(
        f"momentum path: max relative error {rel:.2e}, offsets {zero:.2e} of rms tau, cond {doc['condition_number']:.4g}"
    )
    assert rel < 0.02 and zero < 0.02


def test_noise_free_signals_give_the_base_parameters_to_1e8(loop):
    """Noise-free means the plant's exact signals at the log's samples: q, dq as integrated and
    ddq = the plant's forward dynamics at (q_k, dq_k) under tau_k and its friction (a log with ddq
    columns, written at 17 digits). Then the fit is exact up to rounding: within 1e-8 relative (the
    offsets within 1e-8 of the rms torque)."""
    run, plant, coulomb = loop["run"], loop["plant"], loop["coulomb"]
    fv = np.array([float(link.damping) for link in plant.links])
    friction = fv * run.dq + coulomb * np.sign(run.dq)
    ddq = GeneratedModel(plant).forward_dynamics(run.q, run.dq, run.tau - friction)
    log = loop["tmp"] / "exact.csv"
    cols = [("t", run.t)] + joint_columns("q", run.q) + joint_columns("dq", run.dq) + joint_columns("ddq", ddq)
    write_columns(log, plant.name, cols + joint_columns("tau", run.tau))
    out = loop["tmp"] / "fit_exact"
    assert cli.main(["fit", "--robot", str(NOMINAL), "--log", str(log), "--out", str(out), "--min-speed", "0"]) == 0
    doc = json.loads((out / "fit.json").read_text(encoding="utf-8"))
    assert doc["signals"]["ddq"].startswith("logged")
    rel, zero = _errors(loop, doc)
    print(f"noise-free: max relative error {rel:.2e}, offsets {zero:.2e} of rms tau")
    assert rel < 1e-8 and zero < 1e-8


def _inverse_dynamics(model, q, dq, ddq):
    mass = model.mass_matrix(q)
    return np.einsum("bij,bj->bi", mass, ddq) + model.coriolis_torque(q, dq) + model.gravity_torque(q)


def test_the_written_robot_predicts_the_plants_torque_within_2_percent(loop):
    """The robot file the fit writes, generated anew (sim.model.GeneratedModel: derived into the cache),
    with its damping and fit.json's Coulomb and offset terms, predicts the true plant's joint torque on a
    separate trajectory (other frequencies and amplitudes, exact q, dq, ddq) within 2 % rms; a written file
    whose com, inertia or mass is not the consistent theta (K theta != theta_b) misses it."""
    out = loop["tmp"] / "fit_torque"
    doc = json.loads((out / "fit.json").read_text(encoding="utf-8")) if (out / "fit.json").exists() else _fit(loop, out)
    fitted = load_robot(out / doc["physical"]["robot_file"])
    t = np.arange(0.0, 8.0, 2e-3)
    rng = np.random.default_rng(7)
    amp = rng.uniform(0.3, 0.8, (3, 3))
    w = 2 * np.pi * np.array([0.13, 0.31, 0.57])
    phase = rng.uniform(0, 2 * np.pi, (3, 3))
    arg = w[None, None, :] * t[:, None, None] + phase[None]
    q = np.array([-np.pi / 2, 0, 0]) + (amp * np.sin(arg)).sum(-1)
    dq = (amp * w * np.cos(arg)).sum(-1)
    ddq = (-amp * w**2 * np.sin(arg)).sum(-1)
    plant = loop["plant"]
    fv_true = np.array([float(link.damping) for link in plant.links])
    true = _inverse_dynamics(GeneratedModel(plant), q, dq, ddq) + fv_true * dq + loop["coulomb"] * np.sign(dq)
    fv = np.array([float(link.damping) for link in fitted.links])
    fc, fo = np.array(doc["physical"]["coulomb"]), np.array(doc["physical"]["offset"])
    predicted = _inverse_dynamics(GeneratedModel(fitted), q, dq, ddq) + fv * dq + fc * np.sign(dq) + fo
    rms_pct = 100 * np.sqrt(np.mean((predicted - true) ** 2)) / np.sqrt(np.mean(true**2))
    print(f"regenerated model: {rms_pct:.3g} % rms of the plant's torque")
    assert rms_pct < 2
