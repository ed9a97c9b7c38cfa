"""Run a firmware ELF under qemu-system-arm (mps2-an386) and collect its results.

The firmware talks through semihosting only: its stdout arrives on QEMU's
stdout and its exit status is QEMU's exit status. With the instruction
counting plugin loaded, the counts of the measured regions come back too.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

MACHINE = "mps2-an386"
DEFAULT_TIMEOUT = 120.0

# firmware/fw_exit_codes.h
EXIT_MEANINGS = {
    0: "ok",
    2: "writing to the semihosting stdout failed",
    3: "fault exception or unexpected interrupt",
}


class FirmwareRunError(RuntimeError):
    """The firmware could not be run or did not finish cleanly (one line)."""


@dataclass(frozen=True)
class QemuResult:
    elf: Path
    stdout: str
    stderr: str
    status: int
    seconds: float
    regions: tuple[int, ...] | None  # instructions per measured region, in order
    regions_in_ranges: tuple[int, ...] | None  # of which inside the given address ranges
    total_instructions: int | None


def require_tool(name: str, package: str) -> str:
    """Absolute path of a host tool, or a one-line error naming the package."""
    path = shutil.which(name)
    if path is None:
        raise FirmwareRunError(
            f"{name} not found on PATH: install the Debian package {package} "
            f"(apt-get install --no-install-recommends {package})"
        )
    return path


def marker_addresses(elf: Path, nm: str = "arm-none-eabi-nm") -> tuple[int, int]:
    """First-instruction addresses of fw_region_begin / fw_region_end (Thumb bit cleared)."""
    tool = require_tool(nm, "binutils-arm-none-eabi")
    out = subprocess.run([tool, "--defined-only", str(elf)], check=True, capture_output=True, text=True).stdout
    found: dict[str, int] = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] in ("fw_region_begin", "fw_region_end"):
            found[parts[2]] = int(parts[0], 16) & ~1
    for name in ("fw_region_begin", "fw_region_end"):
        if name not in found:
            raise FirmwareRunError(f"{elf}: symbol {name} missing (is firmware/fw_region.c linked in?)")
    return found["fw_region_begin"], found["fw_region_end"]


def _parse_counts(path: Path, elf: Path) -> tuple[tuple[int, ...], tuple[int, ...], int | None]:
    regions: list[int] = []
    in_ranges: list[int] = []
    total = None
    for lineno, line in enumerate(path.read_text().splitlines(), 1):
        kind, _, value = line.partition(" ")
        if kind == "region":
            count, _, ranged = value.partition(" ")
            regions.append(int(count))
            in_ranges.append(int(ranged))
        elif kind == "total":
            total = int(value)
        elif kind == "error":
            raise FirmwareRunError(f"{elf}: instruction counter: {value} (plugin output line {lineno})")
        else:
            raise FirmwareRunError(f"{elf}: instruction counter: unexpected line {lineno}: {line!r}")
    return tuple(regions), tuple(in_ranges), total


def run_firmware(
    elf: Path,
    plugin: Path | None = None,
    timeout: float = DEFAULT_TIMEOUT,
    qemu: str = "qemu-system-arm",
    ranges: list[tuple[int, int]] | None = None,
    expect_status: int | None = 0,
) -> QemuResult:
    """Run elf to completion; with plugin, count the instructions of each measured region
    (and, given address ranges [lo, hi), how many of them ran inside those ranges).

    Raises FirmwareRunError on a missing tool, a timeout, an exit status other
    than expect_status (None: any) or a pairing error of the region markers.
    """
    elf = Path(elf)
    if not elf.is_file():
        raise FirmwareRunError(f"{elf}: no such firmware image (run `make firmware-build`)")
    qemu_path = require_tool(qemu, "qemu-system-arm")
    cmd = [
        qemu_path,
        "-M",
        MACHINE,
        "-nographic",
        "-monitor",
        "none",
        "-serial",
        "null",
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
        str(elf),
    ]
    with tempfile.TemporaryDirectory(prefix="fw-qemu-") as tmp:
        counts_path = Path(tmp) / "counts.txt"
        if plugin is not None:
            plugin = Path(plugin)
            if not plugin.is_file():
                raise FirmwareRunError(f"{plugin}: instruction-counting plugin not built (run `make firmware-build`)")
            begin, end = marker_addresses(elf)
            spec = f"{plugin.resolve()},begin={begin:#x},end={end:#x},out={counts_path}"
            if ranges:
                ranges_path = Path(tmp) / "ranges.txt"
                ranges_path.write_text("".join(f"{lo:x} {hi:x}\n" for lo, hi in ranges))
                spec += f",ranges={ranges_path}"
            cmd += ["-plugin", spec]
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(
                cmd,
                capture_output=True,
                text=True,
                timeout=timeout,
                stdin=subprocess.DEVNULL,
                env={**os.environ, "LC_ALL": "C"},
            )
        except subprocess.TimeoutExpired:
            raise FirmwareRunError(
                f"{elf}: qemu-system-arm did not finish within {timeout:g} s (firmware hung or never reached exit())"
            ) from None
        seconds = time.perf_counter() - t0
        if expect_status is not None and proc.returncode != expect_status:
            meaning = EXIT_MEANINGS.get(proc.returncode, "unknown status")
            detail = (proc.stderr.strip().splitlines() or proc.stdout.strip().splitlines() or [""])[-1]
            raise FirmwareRunError(
                f"{elf}: exit status {proc.returncode} ({meaning}), expected {expect_status}; last message: {detail!r}"
            )
        regions, in_ranges, total = None, None, None
        if plugin is not None:
            if not counts_path.is_file():
                raise FirmwareRunError(f"{elf}: instruction counter wrote no output ({proc.stderr.strip()!r})")
            regions, in_ranges, total = _parse_counts(counts_path, elf)
    return QemuResult(
        elf=elf,
        stdout=proc.stdout,
        stderr=proc.stderr,
        status=proc.returncode,
        seconds=seconds,
        regions=regions,
        regions_in_ranges=in_ranges,
        total_instructions=total,
    )
