"""The firmware for a spatial arm: the Panda's model and one controller in float on the Cortex-M4F.

The Panda (example-robot-data's URDF, 7 joints, fingers locked) is generated
with `python -m derive --functions` (PANDA_FUNCTIONS: what the simulator needs
to record the run, g, and cartesian_impedance with the observer) into a
temporary folder, and the one documented command (firmware/README.md,
"Spatial arms")

    python -m firmware --scenario firmware/scenarios/panda_cartesian_impedance.yaml --generated DIR --build B

simulates that scenario on the reduced code, records it, builds both firmware
variants and the host reference, runs them under QEMU mps2-an386 and compares
every output with its rounding bound (firmware/rounding_bound.py, on the
reduced spec's shared lowering). Facts checked: the check passes with every
entry within its bound; the figures (instructions per call of each function
and of the controller step, stack, text) exist; the reduced folder holds the
selected functions (with their _sc and batch entries) and none other, and says
what it added; an unknown name is refused in one line with the valid names,
nothing written; nothing of the repository's tracked files changed.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest
import urdf_helpers

from derive.__main__ import main as derive_main
from derive.codegen.sincos_inputs import MODEL_TERMS

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "firmware/scenarios/panda_cartesian_impedance.yaml"
# The simulator's functions (firmware.__main__.SIMULATOR_FUNCTIONS), g, and the controller with its observer.
PANDA_FUNCTIONS = (
    "fk",
    "fk_jacobian",
    "tcp_velocity",
    "manipulability",
    "mass_matrix",
    "gravity_torque",
    "forward_dynamics",
    "cartesian_impedance",
    "observer_step",
)
MAX_STEPS = 101
# Functions of the whole spatial spec that the selection must leave out (the 4.3 MB of panda.c).
NOT_SELECTED = ("complete_control", "operational_space_control", "manipulability_gradient", "coriolis_matrix")


def _git_status() -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, check=True, capture_output=True, text=True).stdout


def _derive_args(out: Path, functions: str) -> list[str]:
    path, kwargs = urdf_helpers.arm("panda")
    return [
        "--robot",
        str(path),
        "--tip",
        kwargs["tip"],
        "--lock",
        ",".join(kwargs["lock"]),
        "--name",
        "panda",
        "--functions",
        functions,
        "--out",
        str(out),
    ]


@pytest.fixture(scope="module")
def panda_run(tmp_path_factory):
    """The reduced Panda generated, then the firmware check run on it: (gen, build, stdout, seconds)."""
    before = _git_status()
    root = tmp_path_factory.mktemp("panda_firmware")
    gen, build = root / "gen", root / "build"
    t0 = time.perf_counter()
    assert derive_main(_derive_args(gen, ",".join(PANDA_FUNCTIONS))) == 0
    t_gen = time.perf_counter() - t0
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "firmware",
            "--scenario",
            SCENARIO,
            "--generated",
            str(gen),
            "--build",
            str(build),
            "--max-steps",
            str(MAX_STEPS),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    t_fw = time.perf_counter() - t0 - t_gen
    assert proc.returncode == 0, (
        f"python -m firmware for the Panda failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )
    print(f"\nPanda subset: generation {t_gen:.1f} s, firmware build + check {t_fw:.1f} s")
    assert _git_status() == before, "the run changed the repository's tracked files (git status differs)"
    return gen, build, proc.stdout


def test_panda_float_firmware_matches_the_double_host_within_the_rounding_bound(panda_run):
    """Every output of every recorded step (each stateless function the recording feeds, the
    cartesian_impedance_sc step and the observer's state) of both float builds lies within its
    rigorous rounding bound of the host's double result."""
    gen, build, stdout = panda_run
    assert "firmware check passed" in stdout, stdout[-2000:]
    figures = json.loads((build / "figures.json").read_text())
    assert figures["ok"] is True
    api = json.loads((gen / "api" / "panda.json").read_text())
    recorded = {"q", "dq", "tau", "dt", "x_d", "R_d", "K", "D", "K_I", "b", "D_null", "q_d", "eps", "lam"}
    expected = {
        fn["name"] for fn in api["functions"] if not fn["uses_state"] and {a["name"] for a in fn["inputs"]} <= recorded
    }
    assert {"mass_matrix", "gravity_torque", "cartesian_impedance"} <= expected
    for variant in ("params", "folded"):
        comparison = figures["comparison"][variant]
        missing = expected - set(comparison)
        assert not missing, f"{variant}: the driver did not call {sorted(missing)}"
        step = {"control_step", "observer_init_sigma", "observer_init_tau_hat", "observer_sigma", "observer_tau_hat"}
        assert step <= set(comparison), f"{variant}: controller step outputs missing: {sorted(step - set(comparison))}"
        steps = comparison["control_step"]["entries"] // 7
        assert steps == MAX_STEPS, f"{variant}: {steps} steps compared, {MAX_STEPS} recorded"
        assert comparison["mass_matrix"]["entries"] == 49 * steps
        ratio = max(x["max_ratio"] for x in comparison.values())
        assert 0.0 < ratio <= 1.0 + 2.0**-20, f"{variant}: largest |fw - host| / bound {ratio}"
        assert comparison["observer_tau_hat"]["max_abs_error"] > 0.0, "the observer's float state equals the double's"


def test_panda_firmware_figures_exist(panda_run):
    """The figures of both builds are measured: instructions per call of each called function and of the
    full controller step (joint trig + cartesian_impedance_sc + observer_step_sc), the stack (static
    frames and painted depth) and the text of the generated code, the linked set and the controller set."""
    _, build, stdout = panda_run
    assert "instructions per full controller step" in stdout
    figures = json.loads((build / "figures.json").read_text())["figures"]
    for variant in ("params", "folded"):
        per = figures[variant]["instructions"]["per_label"]
        for label in ("control_step", "cartesian_impedance_sc", "joint_trig", "mass_matrix", "gravity_torque"):
            assert per[label]["median"] > 0 and per[label]["calls"] >= 1, (variant, label, per.get(label))
        assert per["control_step"]["calls"] == MAX_STEPS
        stack = figures[variant]["stack"]
        assert stack["deepest_static_bytes"] > 0 and stack["deepest_measured_bytes"] > 0
        assert "observer_step_sc" in stack["static_frames"]
        size = figures[variant]["size"]
        assert size["generated_all"]["text"] > size["firmware_set_text"] >= size["controller_set_text"] > 0
        assert size["per_function_text"]["cartesian_impedance_sc"] > 0


def test_selected_functions_only(panda_run):
    """The folder holds exactly the selected functions, observer_init added (and said so in the manifest's
    selection), each with its batch entry and its _sc twin, in every target (C, numpy, CasADi, manifest);
    the functions not selected appear in none of them."""
    gen, _, _ = panda_run
    api = json.loads((gen / "api" / "panda.json").read_text())
    names = [fn["name"] for fn in api["functions"]]
    assert set(names) == set(PANDA_FUNCTIONS) | {"observer_init"}
    assert api["selection"]["requested"] == [n for n in names if n != "observer_init"]
    assert [a["function"] for a in api["selection"]["added"]] == ["observer_init"]
    assert [c["name"] for c in api["controllers"][1:]] == ["cartesian_impedance"]
    # _sc twins as in the whole spec: the model terms, the controllers and the observer (sincos_inputs)
    twins = [fn["name"] for fn in api["functions"] if fn["name"] in MODEL_TERMS or fn["controller"] or fn["uses_state"]]
    assert [fn["name"] for fn in api["functions"] if fn["sincos"]] == twins
    assert {"mass_matrix", "gravity_torque", "cartesian_impedance", "observer_step"} <= set(twins)
    header = (gen / "c" / "panda.h").read_text()
    texts = {
        "C header": header,
        "C source": (gen / "c" / "panda.c").read_text(),
        "C batch": (gen / "c" / "panda_batch.h").read_text(),
        "numpy": (gen / "python" / "panda.py").read_text(),
        "bindings": (gen / "python" / "panda_c.py").read_text(),
        "CasADi": (gen / "casadi" / "panda_casadi.py").read_text(),
        "manifest": json.dumps(api),
    }
    for name in names:
        assert f"panda_{name}(" in header and f"panda_{name}_batch(" in texts["C batch"], name
        assert (f"panda_{name}_sc(" in header) == (name in twins), name
        assert (gen / "casadi" / "panda" / f"{name}.casadi").is_file(), name
    for name in NOT_SELECTED:
        for where, text in texts.items():
            assert name not in text, f"{name} (not selected) appears in the {where}"
    assert sorted(p.stem for p in (gen / "casadi" / "panda").glob("*.casadi")) == sorted(names)


def test_unknown_function_is_refused_in_one_line(tmp_path, capsys):
    """python -m derive --functions with an unknown name exits 2 with one line naming the option, the
    unknown name and the valid names (an _sc entry named for its function), and writes nothing."""
    out = tmp_path / "gen"
    assert derive_main(_derive_args(out, "mass_matrix,no_such_function,fk_sc")) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("error: --functions: unknown functions no_such_function, fk_sc"), err
    assert "select fk" in err and "valid: fk, fk_quaternion," in err and "cartesian_impedance" in err, err
    assert not out.exists(), "a refused selection wrote its folder"
