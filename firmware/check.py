"""python -m firmware.check --build build/firmware --robot robots/planar3.yaml --api generated/api/arm3.json
(a URDF --robot with the python -m derive flags that chose its chain: --tip, --lock, --base, --name, --gravity)

The whole `make firmware` check, on what `make firmware-build` produced:
1. the counting plugin counts known instruction streams exactly, and a
   faulting firmware ends with its fault status (plugin/selftest.c);
2. the host reference (the driver and the generated C in double) runs, and
   its controller step's torque is the torque the simulated loop applied
   (the recording is that controller's closed loop);
3. each firmware build (parameters in the struct, folded) runs under
   qemu-system-arm with a timeout, and every output of every step lies within
   its float rounding-error bound of the host's double result; the bound's
   bodies have the op counts the generated header states for those functions
   (so the bound is for the code that was compiled);
4. the figures: size, stack, instructions per step.
Prints a summary and the figures, writes DIR/figures.json (through
armgen.output: DIR, a build folder, is checked before the first run, and the
check replaces only the figures.json its manifest DIR/.armgen/firmware-check.json
names); exit status 1 if any check fails, 2 if something could not be run at all.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armgen.output import OutputError as FolderError
from armgen.output import OutputFolder

from . import figures as fig
from .compare import Comparison, compare_runs
from .linkmap import LinkMapError, read_link_map, runtime_text_ranges
from .outputs import DriverOutput, OutputError, parse_driver_output
from .qemu_run import DEFAULT_TIMEOUT, FirmwareRunError, run_firmware
from .record_inputs import Recording, RecordingError, load_manifest, load_recording
from .rounding_bound import LabelBound, RobotSource, bound_driver_outputs, lowered_body, robot_of

VARIANTS = {"params": False, "folded": True}  # name -> parameters folded in
FAULT_STATUS = 3  # firmware/fw_exit_codes.h FW_EXIT_FAULT
# Recorded torque (float-rounded inputs, CSV's 10 digits) vs host torque: an
# input rounding of u |q| moves tau by ~|dtau/dq| u |q| ~ 1e-5 N m; a wrong
# gain or target would move it by 0.1 .. 10 N m.
CLOSED_LOOP_TOLERANCE = 1e-4


def plugin_selftest(build: Path, timeout: float) -> list[str]:
    """Problems found by the plugin's self-test firmware (empty list: exact)."""
    problems = []
    plugin = build / "plugin" / "libinsn_count.so"
    res = run_firmware(build / "selftest" / "selftest.elf", plugin=plugin, timeout=timeout)
    expected = [int(line.split()[1]) for line in res.stdout.splitlines() if line.startswith("expect ")]
    if not expected:
        problems.append("plugin self-test printed no expectations")
    if list(res.regions) != expected:
        problems.append(f"plugin counts {list(res.regions)} != instruction streams {expected}")
    fault = run_firmware(build / "selftest" / "fault.elf", timeout=timeout, expect_status=None)
    if fault.status != FAULT_STATUS:
        problems.append(f"faulting firmware exited with {fault.status}, expected the fault status {FAULT_STATUS}")
    return problems


def run_host(build: Path, timeout: float) -> DriverOutput:
    exe = build / "host" / "reference"
    if not exe.is_file():
        raise FirmwareRunError(f"{exe}: host reference not built (run `make firmware-build`)")
    try:
        proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FirmwareRunError(f"{exe}: did not finish within {timeout:g} s") from None
    if proc.returncode != 0:
        raise FirmwareRunError(f"{exe}: exit status {proc.returncode}: {proc.stderr.strip()[-200:]!r}")
    return parse_driver_output(proc.stdout, str(exe))


def closed_loop_problems(host: DriverOutput, recording: Recording) -> tuple[list[str], float]:
    steps, tau = host.series("control_step")
    recorded = recording.arrays["tau"][steps].astype(np.float64)
    dev = np.abs(tau - recorded) / (1.0 + np.abs(recorded))
    worst = float(dev.max())
    if worst > CLOSED_LOOP_TOLERANCE:
        k, i = np.unravel_index(np.argmax(dev), dev.shape)
        return (
            [
                f"recording: host {recording.controller} torque {tau[k, i]:.9g} differs from the simulated loop's "
                f"{recorded[k, i]:.9g} at step {steps[k]} joint {i + 1}: the recording's gains or targets are "
                f"not the ones the simulation ran with"
            ],
            worst,
        )
    return [], worst


@dataclass(frozen=True)
class VariantRun:
    variant: str
    output: DriverOutput  # what the firmware printed
    bounds: dict[str, LabelBound]  # rounding-error bound of every output
    comparison: Comparison
    figures: dict
    seconds: float  # wall time of the QEMU run


def printed_op_counts(header: Path) -> dict[str, tuple[int, int]]:
    """function -> (ops with parameters, ops folded) from the generated header's comments."""
    counts, name = {}, None
    for line in Path(header).read_text(encoding="utf-8").splitlines():
        m = re.match(r"^ \* ops: (\d+) with parameters from p, (\d+) with ", line)
        if m and name:
            counts[name] = (int(m.group(1)), int(m.group(2)))
        elif m := re.match(r"^ \* (\w+): ", line):
            name = m.group(1)
    return counts


def body_problems(api: dict, api_path: Path, robot_path: str | RobotSource, recording: Recording) -> list[str]:
    """Bodies the bound evaluates whose op counts differ from the compiled C's header comment."""
    header = Path(api_path).parent.parent / api["files"]["c_header"]
    printed = printed_op_counts(header)
    prefix = api["c"]["params_default"][: -len("params_default")]
    init = next(f["name"] for f in api["functions"] if f["uses_state"] and not any(a["in_state"] for a in f["inputs"]))
    step = next(f["name"] for f in api["functions"] if f["uses_state"] and any(a["in_state"] for a in f["inputs"]))
    problems = []
    for name in [*recording.calls, recording.controller + "_sc", init, step + "_sc"]:
        if prefix + name not in printed:
            problems.append(f"{header}: no op count for {prefix + name}")
            continue
        for column, folded in ((0, False), (1, True)):
            ops = lowered_body(robot_path, name, folded)[1].ops
            if ops != printed[prefix + name][column]:
                problems.append(
                    f"{header}: {prefix + name} has {printed[prefix + name][column]} ops "
                    f"({'folded' if folded else 'params'}), the bound's body {ops}: the C was "
                    f"generated from another derivation than {robot_path}"
                )
    return problems


def run_variant(
    build: Path, variant: str, robot_path: str | RobotSource, host: DriverOutput, recording: Recording, timeout: float
) -> VariantRun:
    vdir = build / variant
    ranges = runtime_text_ranges(read_link_map(vdir / "firmware.map"))
    res = run_firmware(
        vdir / "firmware.elf", plugin=build / "plugin" / "libinsn_count.so", timeout=timeout, ranges=ranges
    )
    out = parse_driver_output(res.stdout, f"{vdir / 'firmware.elf'} under QEMU")
    if out.folded != VARIANTS[variant]:
        raise OutputError(
            f"{vdir / 'firmware.elf'}: built with fold={out.header['fold']}, expected the {variant} build"
        )
    bounds = bound_driver_outputs(recording, robot_path, folded=VARIANTS[variant])
    robot, controller = out.header["robot"], out.header["controller"]
    figures = {
        "size": fig.size_figures(vdir, robot, vdir / f"{robot}.o", controller),
        "stack": fig.stack_figures(vdir, robot, out.stack),
        "instructions": fig.instruction_figures(out.regions, res.regions, res.regions_in_ranges, controller),
    }
    return VariantRun(variant, out, bounds, compare_runs(out, host, bounds), figures, res.seconds)


def _summary(variant: str, c: Comparison, seconds: float) -> list[str]:
    lines = [
        f"{variant}: {c.entries} outputs over {len(c.labels)} labels compared, QEMU run {seconds:.2f} s: "
        + ("all within their rounding bound" if c.ok else f"{len(c.failures)} FAILURES")
    ]
    worst = max(c.labels.values(), key=lambda r: r.max_ratio, default=None)
    if worst is not None:
        lines.append(f"  largest |float - double| / bound: {worst.max_ratio:.3f} ({worst.label}, {worst.worst})")
    amb = sum(r.ambiguous_steps for r in c.labels.values())
    if amb:
        lines.append(f"  {amb} label-steps where a Piecewise branch could flip in float (bound covers both)")
    lines.extend(f"  FAIL {f}" for f in c.failures[:25])
    return lines


def write_json_atomic(folder: OutputFolder, name: str, data) -> None:
    """folder/name as JSON, in one transaction of the folder's owner."""
    with folder.transaction() as tx:
        with open(tx.path(name), "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1, default=float)


def open_build(build: Path) -> OutputFolder:
    """The build folder, opened for figures.json: it holds the make rules' files by design (shared)."""
    return OutputFolder(build, "firmware-check", tool="python -m firmware.check", shared=True, option="--build")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m firmware.check", description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, default=Path("build/firmware"))
    ap.add_argument("--robot", default="robots/planar3.yaml", help="robot file the generated C was made from")
    urdf = ap.add_argument_group("a URDF --robot: the python -m derive flags that chose its chain")
    for flag in ("base", "tip", "name", "gravity"):
        urdf.add_argument(f"--{flag}", default=None)
    urdf.add_argument("--lock", default="", help="comma-separated joints held at 0")
    ap.add_argument(
        "--api",
        type=Path,
        default=Path("generated/api/arm3.json"),
        help="the robot's manifest, api/<robot>.json beside the generated c/ folder",
    )
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per QEMU run")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    try:
        folder = open_build(args.build)  # before the QEMU runs: a folder we cannot write fails now
    except FolderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        problems = plugin_selftest(args.build, args.timeout)
        recording = load_recording(args.build / "recording" / "recording.npz")
        api = load_manifest(args.api)
        urdf_args = {k: getattr(args, k) for k in ("base", "tip", "name", "gravity") if getattr(args, k) is not None}
        urdf_args["lock"] = tuple(x.strip() for x in args.lock.split(",") if x.strip())
        # the spec the C was printed from: the robot file, a URDF's chain, and the manifest's --functions
        robot = robot_of(args.robot, urdf_args, api)
        problems += body_problems(api, args.api, robot, recording)
        host = run_host(args.build, args.timeout)
        loop_problems, loop_dev = closed_loop_problems(host, recording)
        problems += loop_problems
        results = {v: run_variant(args.build, v, robot, host, recording, args.timeout) for v in VARIANTS}
    except (FirmwareRunError, OutputError, RecordingError, LinkMapError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except subprocess.CalledProcessError as exc:
        print(
            f"error: {' '.join(map(str, exc.cmd))}: exit status {exc.returncode}: {(exc.stderr or '').strip()[-200:]}",
            file=sys.stderr,
        )
        return 2
    print(f"recording: {recording.source}")
    print(
        f"plugin self-test: {'exact' if not problems else 'FAILED'}; closed loop: host torque matches the "
        f"simulated loop's to {loop_dev:.2g} (relative to 1 + |tau|)"
    )
    for p in problems:
        print(f"  FAIL {p}")
    ok = not problems
    for v, r in results.items():
        print("\n".join(_summary(v, r.comparison, r.seconds)))
        ok &= r.comparison.ok
    figs = {v: r.figures for v, r in results.items()}
    print(fig.format_figures(figs))
    try:
        write_json_atomic(
            folder,
            "figures.json",
            {
                "ok": ok,
                "recording": recording.source,
                "figures": figs,
                "comparison": {
                    v: {
                        lab: {"entries": x.entries, "max_abs_error": x.max_abs_error, "max_ratio": x.max_ratio}
                        for lab, x in r.comparison.labels.items()
                    }
                    for v, r in results.items()
                },
            },
        )
    except FolderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(
        f"\nfirmware check {'passed' if ok else 'FAILED'} in {time.perf_counter() - t0:.1f} s; "
        f"figures in {args.build / 'figures.json'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
