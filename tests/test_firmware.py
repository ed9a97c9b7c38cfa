"""The firmware target (issue 5): the generated controller on a Cortex-M4F under QEMU.

Runs on what `make firmware-build` produced (a TEST_PREREQS of `make test`).
Nothing here skips: a missing toolchain, QEMU or build is a failure that
says what to install or build.
"""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from firmware import check
from firmware.compare import compare_runs
from firmware.figures import stack_usage_file
from firmware.linkmap import read_link_map, runtime_text_ranges
from firmware.outputs import OutputError, parse_driver_output
from firmware.qemu_run import marker_addresses, run_firmware
from firmware.record_inputs import (
    RecordingError,
    load_manifest,
    load_recording,
    read_trajectory,
    record,
    render_c,
    write_recording,
)
from firmware.rounding_bound import bound_call, lowered_body

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "firmware"
ROBOT_FILE = str(ROOT / "robots" / "planar3.yaml")
API = ROOT / "generated" / "api" / "arm3.json"
PLUGIN = BUILD / "plugin" / "libinsn_count.so"
TIMEOUT = 120.0
TOOLS = {
    "arm-none-eabi-gcc": "gcc-arm-none-eabi",
    "arm-none-eabi-nm": "binutils-arm-none-eabi",
    "qemu-system-arm": "qemu-system-arm",
    "gcc": "gcc",
}


def require_build(path: Path) -> Path:
    for tool, package in TOOLS.items():
        assert shutil.which(tool), f"{tool} not on PATH: apt-get install --no-install-recommends {package}"
    assert path.exists(), f"{path} missing: run `make firmware-build` (part of `make test`)"
    return path


@cache
def recording():
    return load_recording(require_build(BUILD / "recording" / "recording.npz"))


@cache
def host_output():
    require_build(BUILD / "host" / "reference")
    return check.run_host(BUILD, TIMEOUT)


@cache
def variant_run(variant: str) -> check.VariantRun:
    """One firmware build run under QEMU, compared with the host, with its figures."""
    require_build(BUILD / variant / "firmware.elf")
    return check.run_variant(BUILD, variant, ROBOT_FILE, host_output(), recording(), TIMEOUT)


# ------------------------------------------------------- emulator and plugin


def test_plugin_counts_known_instruction_streams_exactly():
    elf = require_build(BUILD / "selftest" / "selftest.elf")
    res = run_firmware(elf, plugin=require_build(PLUGIN), timeout=TIMEOUT)
    expected = [int(line.split()[1]) for line in res.stdout.splitlines() if line.startswith("expect ")]
    assert len(expected) == 7, f"self-test printed {len(expected)} expectations: {res.stdout!r}"
    assert list(res.regions) == expected, f"plugin counted {list(res.regions)}, the instruction streams hold {expected}"
    assert list(res.regions_in_ranges) == [0] * len(expected), "no address ranges were given, yet some counted"


def test_fault_exception_ends_the_run_with_the_fault_status():
    res = run_firmware(require_build(BUILD / "selftest" / "fault.elf"), timeout=TIMEOUT, expect_status=None)
    assert res.status == check.FAULT_STATUS, (
        f"an undefined instruction should end in the fault handler with status {check.FAULT_STATUS}, "
        f"QEMU returned {res.status}; stdout {res.stdout[-200:]!r} stderr {res.stderr[-200:]!r}"
    )


def test_region_markers_are_two_distinct_functions():
    begin, end = marker_addresses(require_build(BUILD / "params" / "firmware.elf"))
    assert begin != end, f"fw_region_begin and fw_region_end share address {begin:#x} (folded by the compiler)"


# ------------------------------------------------------------ the recording


def test_recording_is_the_closed_loop_of_the_complete_control_law():
    problems, worst = check.closed_loop_problems(host_output(), recording())
    assert not problems, problems[0]
    assert worst <= check.CLOSED_LOOP_TOLERANCE


def test_recording_covers_the_wall_contact():
    # The observer must see the contact: Task 10's point is its reaction to it.
    tau_hat = host_output().series("observer_tau_hat")[1]
    assert np.max(np.abs(tau_hat)) > 5.0, (
        f"largest external-torque estimate {np.max(np.abs(tau_hat)):.3g} N m: the recorded run never touches the wall"
    )


def test_recording_c_literals_are_the_recorded_floats():
    rec = recording()
    text = (BUILD / "recording" / "recording.c").read_text()
    literals = re.findall(r"(-?(?:0x[0-9a-f.]+p[-+]\d+|0\.0))f", text)
    values = np.array([float.fromhex(x) if "x" in x else float(x) for x in literals])
    flat = np.concatenate([np.concatenate([rec.arrays[name][k] for name in rec.arrays]) for k in range(rec.steps)])
    assert values.size == flat.size, f"{values.size} literals in recording.c, {flat.size} recorded values"
    bad = np.nonzero(values != flat.astype(np.float64))[0]
    assert bad.size == 0, f"literal {bad[0]} is {values[bad[0]]!r}, the recording holds {flat[bad[0]]!r}"


def _trajectory_csv(path: Path, rows: list[list[str]]):
    header = ["t"] + [f"{g}{i}" for g in ("q", "dq", "tau") for i in (1, 2, 3)]
    path.write_text(",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows))


def test_recorder_rejects_a_nonfinite_sample_naming_file_row_and_column(tmp_path):
    csv = tmp_path / "trajectory.csv"
    good = ["0"] + ["0.1"] * 9
    bad = ["0.01"] + ["0.1"] * 4 + ["nan"] + ["0.1"] * 4
    _trajectory_csv(csv, [good, bad])
    with pytest.raises(RecordingError) as err:
        read_trajectory(csv, 3)
    message = str(err.value)
    assert str(csv) in message and "row 3" in message and "dq2" in message and "\n" not in message, message


def test_recorder_writes_all_files_or_none(tmp_path, monkeypatch):
    traj = {"t": np.array([0.0, 0.01, 0.02]), "q": np.zeros((3, 3)), "dq": np.zeros((3, 3)), "tau": np.zeros((3, 3))}
    gains = {
        "x_d": [0.0, 0.5],
        "K": np.eye(2),
        "D": np.eye(2),
        "D_null": np.eye(3),
        "k_s": 0.0,
        "m_threshold": 0.0,
        "eps": 1e-6,
        "lam": 0.01,
        "b": np.ones(3),
        "K_I": np.eye(3),
    }
    api = load_manifest(API)
    rec = record(api, traj, 3, "complete_control", gains, 10, "test")
    out = tmp_path / "rec"
    write_recording(record(api, traj, 3, "complete_control", gains | {"lam": 0.5}, 10, "old"), out, api)  # previous
    before = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as m:
        m.setattr(np, "savez", disk_full)  # the last of the three files fails
        with pytest.raises(OSError):
            write_recording(rec, out, api)
    after = {p: p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}
    assert after == before, "a failed write changed the previous recording or left files behind"
    write_recording(rec, out, api)
    assert load_recording(out / "recording.npz").steps == 3
    assert render_c(rec) == (out / "recording.c").read_text()
    sizes = {a["name"]: a["size"] for fn in api["functions"] for a in fn["inputs"]}
    assert all(rec.arrays[name].shape == (3, sizes[name]) for name in rec.arrays)


def test_driver_output_parser_rejects_a_run_that_stopped_early():
    text = "fw robot=arm3 dof=3 real_bytes=4 fold=0 steps=1 source=x\nr 0 fk\no 0 fk 3f800000 00000000 00000000\n"
    with pytest.raises(OutputError, match="before 'fw-end'"):
        parse_driver_output(text, "truncated")
    ok = parse_driver_output(text + "fw-end\n", "complete")
    assert ok.values[(0, "fk")].tolist() == [1.0, 0.0, 0.0]


# --------------------------------------------------- float target vs host


@pytest.mark.parametrize("variant", ["params", "folded"])
def test_float_firmware_matches_the_double_host_within_the_rounding_bound(variant):
    comparison = variant_run(variant).comparison
    assert comparison.entries > 40_000, f"only {comparison.entries} outputs compared"
    failures = comparison.failures
    assert not failures, f"{len(failures)} failures, first: " + "; ".join(failures[:5])


@pytest.mark.parametrize("variant", ["params", "folded"])
def test_firmware_differs_from_the_host_so_the_comparison_can_fail(variant):
    # Identical outputs would mean the target did not run in float at all.
    comparison = variant_run(variant).comparison
    largest = max(r.max_abs_error for r in comparison.labels.values())
    assert largest > 0.0, "float firmware and double host agree bit for bit: the target did not run in float"


def test_comparison_flags_an_output_outside_its_bound():
    run = variant_run("params")
    fw = parse_driver_output(run_firmware(BUILD / "params" / "firmware.elf", timeout=TIMEOUT).stdout, "fw")
    key = (7, "complete_control")
    fw.values[key] = fw.values[key].copy()
    fw.values[key][1] += 2.0 * run.bounds["complete_control"].bounds[7, 1]
    broken = compare_runs(fw, host_output(), run.bounds)
    assert len(broken.failures) == 1, broken.failures[:3]
    assert any("complete_control step 7 entry 1" in f for f in broken.failures), broken.failures[:3]


def test_generated_float_object_calls_only_single_precision_math():
    obj = require_build(BUILD / "params" / "arm3.o")
    undefined = subprocess.run(
        ["arm-none-eabi-nm", "-u", str(obj)], check=True, capture_output=True, text=True
    ).stdout.split()
    symbols = {s for s in undefined if s not in ("U", "w")}
    assert symbols <= {"sinf", "cosf", "sqrtf", "fabsf"}, (
        f"the float build of the generated code calls {sorted(symbols - {'sinf', 'cosf', 'sqrtf', 'fabsf'})} "
        "(double math or soft-float helpers)"
    )


# --------------------------------------------------------------- figures


def test_measured_stack_is_at_least_each_functions_static_frame():
    figures = variant_run("params").figures
    frames = stack_usage_file(BUILD / "params" / "arm3.su", "arm3")
    measured = figures["stack"]["measured"]
    # Painting sees only the words a call writes: a frame's lowest word may be
    # alignment padding nothing touches (arm3_complete_control_sc reserves 192 B
    # and never accesses [sp, #0]), so the painted depth may be one word less.
    for fn, depth in measured.items():
        if fn in frames:
            assert depth >= frames[fn][0] - 4, (
                f"{fn}: painted depth {depth} B more than a word below its -fstack-usage frame {frames[fn][0]} B"
            )
    assert 0 < max(measured.values()) < 4096, f"stack measurement out of range: {measured}"


def test_runtime_ranges_hold_the_libm_functions_the_generated_code_calls():
    elf = BUILD / "params" / "firmware.elf"
    ranges = runtime_text_ranges(read_link_map(BUILD / "params" / "firmware.map"))
    table = subprocess.run(
        ["arm-none-eabi-nm", str(require_build(elf))], check=True, capture_output=True, text=True
    ).stdout
    addresses = {p[2]: int(p[0], 16) & ~1 for p in (line.split() for line in table.splitlines()) if len(p) == 3}
    for fn in ("sinf", "cosf", "sqrtf"):
        assert any(lo <= addresses[fn] < hi for lo, hi in ranges), f"{fn} at {addresses[fn]:#x} outside {ranges}"
    assert not any(lo <= addresses["arm3_complete_control"] < hi for lo, hi in ranges)


def test_instruction_counts_are_per_step_and_include_the_library_share():
    figures = variant_run("params").figures
    per = figures["instructions"]["per_label"]
    steps = recording().steps
    assert per["control_step"]["calls"] == steps, f"{per['control_step']['calls']} counted steps of {steps}"
    assert figures["instructions"]["marker_overhead"] == 2, "markers should cost bx lr + bl (see plugin/selftest.c)"
    for label, stats in per.items():
        assert 0 <= stats["runtime_median"] <= stats["median"], f"{label}: {stats}"
    # a full step is the joint trig, the complete law and the observer: more than its first two parts
    assert per["control_step"]["min"] > per["joint_trig"]["min"] + per["complete_control_sc"]["min"]
    # ... and its only libm calls are the shared joint trig: the _sc entry points call none
    assert per["complete_control_sc"]["runtime_median"] == 0, per["complete_control_sc"]
    assert per["control_step"]["runtime_median"] == per["joint_trig"]["runtime_median"], (
        per["control_step"]["runtime_median"],
        per["joint_trig"]["runtime_median"],
    )


# ------------------------------------- the bound against an independent float run


def _host_float_library(tmp_path: Path) -> ctypes.CDLL:
    gen = ROOT / "generated" / "c"
    require_build(gen / "arm3.c")
    lib = tmp_path / "libarm3_float.so"
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-fPIC",
            "-shared",
            "-ffp-contract=off",
            "-DARM3_REAL=float",
            f"-I{gen}",
            str(gen / "arm3.c"),
            "-lm",
            "-o",
            str(lib),
        ],
        check=True,
    )
    return ctypes.CDLL(str(lib))


BOUND_CHECK_FUNCTIONS = (
    "mass_matrix",
    "coriolis_matrix",
    "gravity_torque",
    "forward_dynamics",
    "manipulability_gradient",
    "pseudo_inverse",
    "nullspace_projector",
    "singularity_avoidance",
    "complete_control",
    "complete_control_static",
    "operational_space_control",
    "complete_control_sc",
    "forward_dynamics_sc",
    "fk_sc",
    "jacobian_sc",
    "gravity_torque_sc",
    "mass_matrix_sc",
)


def _float_trig(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sinf, cosf of each float angle, from the C library (what the driver's joint_trig computes)."""
    libm = ctypes.CDLL("libm.so.6")
    for fn in (libm.sinf, libm.cosf):
        fn.restype, fn.argtypes = ctypes.c_float, [ctypes.c_float]
    flat = q.ravel().tolist()
    return (
        np.array([libm.sinf(x) for x in flat], np.float32).reshape(q.shape),
        np.array([libm.cosf(x) for x in flat], np.float32).reshape(q.shape),
    )


def test_host_float_build_stays_within_the_rounding_bound_on_random_states(tmp_path):
    """The bound (of the bodies derive.codegen prints, `_sc` entry points with sin_q, cos_q
    from sinf, cosf) is checked against the generated C compiled for the host in float
    (IEEE single, glibc sinf/cosf), on seeded random states, gains and near-singular
    arms: an evaluation independent of QEMU and of the bound's own arithmetic. A bound
    of another tree than the C's, or sin_q, cos_q taken as exact, can fail it."""
    lib = _host_float_library(tmp_path)
    rng = np.random.default_rng(20240517)
    count = 200
    q = rng.uniform(-np.pi, np.pi, (count, 3))
    q[:40, 1] = rng.uniform(-0.05, 0.05, 40)  # near the stretched-arm singularity
    inputs = {
        "q": q,
        "dq": rng.uniform(-2, 2, (count, 3)),
        "tau": rng.uniform(-30, 30, (count, 3)),
        "x_d": rng.uniform(-0.8, 0.8, (count, 2)),
        "K": np.tile([40.0, 0.0, 0.0, 40.0], (count, 1)),
        "D": np.tile([50.0, 0.0, 0.0, 50.0], (count, 1)),
        "D_null": np.tile(np.eye(3).ravel() * 5.0, (count, 1)),
        "k_s": np.full((count, 1), 0.01),
        "m_threshold": np.full((count, 1), 0.0732),
        "eps": np.full((count, 1), 1e-6),
        "lam": rng.uniform(1e-3, 0.1, (count, 1)),
        "b": rng.uniform(0.0, 2.0, (count, 3)),
    }
    inputs = {k: v.astype(np.float32) for k, v in inputs.items()}
    inputs["sin_q"], inputs["cos_q"] = _float_trig(inputs["q"])
    params = (ctypes.c_float * 13)()
    lib.arm3_params_default(params)
    worst_ratio = {}
    for name in BOUND_CHECK_FUNCTIONS:
        entries, _ = bound_call(ROBOT_FILE, name, False, inputs, count)
        exact = np.stack([b.v for b in entries], axis=1)
        bound = np.stack([b.e for b in entries], axis=1)
        fn = lowered_body(ROBOT_FILE, name, False)[0]
        c_fn = getattr(lib, f"arm3_{name}")
        width = exact.shape[1]
        got = np.empty((count, width))
        for k in range(count):
            args = []
            for arg in fn.inputs:
                value = inputs[arg.name][k]
                args.append(
                    ctypes.c_float(float(value[0])) if arg.is_scalar else (ctypes.c_float * value.size)(*value.tolist())
                )
            out = (ctypes.c_float * width)()
            c_fn(*args, params, out)
            got[k] = np.array(out[:], dtype=np.float64)
        finite = np.isfinite(bound)
        err = np.abs(got - exact)
        bad = finite & ~(err <= bound)
        if np.any(bad):
            k, i = map(int, np.argwhere(bad)[0])
            pytest.fail(
                f"{name} state {k} entry {i}: float C {got[k, i]!r}, exact {exact[k, i]!r}, "
                f"|error| {err[k, i]:.3g} > bound {bound[k, i]:.3g} (q = {inputs['q'][k].tolist()})"
            )
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(finite & (bound > 0), err / bound, 0.0)
        worst_ratio[name] = float(ratio.max())
    # The bound must also be informative: within 1000x of the worst observed error.
    loose = {k: v for k, v in worst_ratio.items() if v < 1e-3}
    assert not loose, f"bound more than 1000x the worst observed error for {loose}"
