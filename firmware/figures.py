"""The firmware's cost figures: code size, stack, instructions per controller step.

- Size: the generated object linked alone, every generated function kept as
  a root (model_closure.elf); its map file splits the image into the
  generated code and the runtime library it pulls in (libm's sinf/cosf/sqrtf
  and what they need). arm-none-eabi-size prints the same totals.
- Stack: -fstack-usage frames of each generated function (static, callees
  excluded), and the depth measured on the target by painting the stack
  (callees, libm included), deepest over every recorded step.
- Instructions: the plugin's exact counts per measured region minus the
  empty region (the markers' own two instructions), over every recorded step,
  with the share executed inside the runtime library.
"""

from __future__ import annotations

import re
import subprocess
from collections import defaultdict
from pathlib import Path

import numpy as np

from .linkmap import InputSection, read_link_map

TARGETS = {"text_bytes": 16 * 1024, "stack_bytes": 1024, "step_instructions": 2000}


def controller_set(controller: str) -> tuple[str, ...]:
    """What a controller built like the driver's step links (plus the driver's own joint_trig loop):
    the step's law (its _sc entry), the observer, the parameters."""
    return (controller, "observer_init", "observer_step_sc", "params_default")


CLOCK_HZ = 168e6
LOOP_HZ = 10e3


def _function_of(section: InputSection, robot: str) -> str | None:
    prefix = f".text.{robot}_"
    return section.name[len(prefix) :] if section.name.startswith(prefix) else None


def size_figures(variant_dir: Path, robot: str, generated_object: Path, controller: str) -> dict:
    closure = read_link_map(variant_dir / "model_closure.map")
    linked = read_link_map(variant_dir / "firmware.map")
    obj = Path(generated_object).resolve()
    per_function: dict[str, int] = {}
    generated = defaultdict(int)
    library = defaultdict(int)
    members = defaultdict(int)
    for s in closure:
        col = s.column
        if col is None:
            continue
        if s.library is None and Path(s.origin).resolve() == obj:
            generated[col] += s.size
            fn = _function_of(s, robot)
            if fn:
                per_function[fn] = per_function.get(fn, 0) + s.size
        elif s.library is not None:
            library[col] += s.size
            members[s.member] += s.size
        else:
            raise ValueError(f"{variant_dir / 'model_closure.map'}: unexpected input {s.origin}")
    in_firmware = sorted(
        {fn for s in linked if s.library is None and Path(s.origin).resolve() == obj and (fn := _function_of(s, robot))}
    )
    image = defaultdict(lambda: defaultdict(int))
    for s in linked:
        if s.column is None:
            continue
        if s.library is None and Path(s.origin).resolve() == obj:
            group = "generated code"
        elif s.library is not None:
            group = s.library
        else:
            group = Path(s.origin).name
        image[group][s.column] += s.size
    return {
        "generated_all": dict(generated),
        "generated_functions": len(per_function),
        "per_function_text": per_function,
        "controller": controller,
        "controller_set_text": sum(per_function.get(fn, 0) for fn in controller_set(controller)),
        "firmware_set_text": sum(per_function[fn] for fn in in_firmware),
        "firmware_set_functions": len(in_firmware),
        "runtime_library": dict(library),
        "runtime_members": dict(sorted(members.items(), key=lambda kv: -kv[1])),
        "image": {k: dict(v) for k, v in image.items()},
        "size_tool": arm_size(
            [variant_dir / generated_object.name, variant_dir / "model_closure.elf", variant_dir / "firmware.elf"]
        ),
    }


def arm_size(paths: list[Path]) -> str:
    out = subprocess.run(["arm-none-eabi-size", *map(str, paths)], check=True, capture_output=True, text=True)
    return out.stdout.rstrip()


_SU_LINE = re.compile(r"^(?P<file>.*):(?P<line>\d+):(?P<col>\d+):(?P<fn>\S+)\t(?P<bytes>\d+)\t(?P<kind>\S+)$")


def stack_usage_file(path: Path, robot: str) -> dict[str, tuple[int, str]]:
    """function -> (frame bytes, qualifier) from a GCC .su file."""
    result = {}
    for lineno, line in enumerate(Path(path).read_text().splitlines(), 1):
        m = _SU_LINE.match(line)
        if not m:
            raise ValueError(f"{path}: line {lineno}: not a -fstack-usage line: {line!r}")
        fn = m.group("fn")
        if fn.startswith(f"{robot}_"):
            result[fn[len(robot) + 1 :]] = (int(m.group("bytes")), m.group("kind"))
    return result


def stack_figures(variant_dir: Path, robot: str, measured: dict[str, int]) -> dict:
    frames = stack_usage_file(variant_dir / f"{robot}.su", robot)
    deepest_static = max(frames.items(), key=lambda kv: kv[1][0])
    measured_fns = {k: v for k, v in measured.items() if k != "empty"}
    deepest_measured = max(measured_fns.items(), key=lambda kv: kv[1]) if measured_fns else ("-", 0)
    return {
        "static_frames": {k: v[0] for k, v in frames.items()},
        "not_static": sorted(k for k, v in frames.items() if v[1] != "static"),
        "deepest_static": deepest_static[0],
        "deepest_static_bytes": deepest_static[1][0],
        "measured": measured_fns,
        "deepest_measured": deepest_measured[0],
        "deepest_measured_bytes": deepest_measured[1],
    }


def instruction_figures(region_labels: list[tuple[int, str]], counts, in_runtime, controller: str) -> dict:
    """Per label: median/min/max instructions (markers' cost removed) and the runtime-library share."""
    if len(region_labels) != len(counts):
        raise ValueError(f"{len(region_labels)} regions printed but {len(counts)} counted")
    calibration = [c for (_, lab), c in zip(region_labels, counts) if lab == "empty"]
    if len(calibration) != 1:
        raise ValueError("expected exactly one empty calibration region")
    overhead = calibration[0]
    per: dict[str, list[tuple[int, int]]] = defaultdict(list)
    by_step: dict[tuple[int, str], tuple[int, int]] = {}
    for (step, lab), c, r in zip(region_labels, counts, in_runtime):
        if lab != "empty":
            per[lab].append((c - overhead, r))
            by_step[(step, lab)] = (c - overhead, r)
    # observer_step_sc alone: the full step minus its other two parts, each
    # measured on the same inputs (deterministic code, identical counts)
    for (step, lab), (c, r) in sorted(by_step.items()):
        parts = [(step, "joint_trig"), (step, controller)]
        if lab == "control_step" and all(p in by_step for p in parts):
            per["observer_step_sc (derived)"].append(
                (c - sum(by_step[p][0] for p in parts), r - sum(by_step[p][1] for p in parts))
            )
    out = {}
    for lab, values in per.items():
        total = np.array([v[0] for v in values])
        runtime = np.array([v[1] for v in values])
        out[lab] = {
            "median": float(np.median(total)),
            "min": int(total.min()),
            "max": int(total.max()),
            "runtime_median": float(np.median(runtime)),
            "calls": int(total.size),
            "per_call": total.tolist(),
        }
    return {"marker_overhead": overhead, "per_label": out}


def format_figures(figs: dict[str, dict]) -> str:
    """figs: variant -> {"size", "stack", "instructions"}; a plain-text table for `make firmware`."""
    t = TARGETS
    lines = [
        "",
        "Firmware figures (Cortex-M4F, arm-none-eabi-gcc -O2, float), parameters in the struct "
        "(params) vs folded in as constants (folded):",
        "",
    ]
    variants = list(figs)
    head = f"{'':46s}" + "".join(f"{v:>14s}" for v in variants)
    lines.append(head)

    def row(name, values, unit=""):
        lines.append(f"{name:46s}" + "".join(f"{v:>14}" for v in values) + (f"  {unit}" if unit else ""))

    s = {v: figs[v]["size"] for v in variants}
    row("code size, text bytes (arm-none-eabi-size/map):", [""] * len(variants))
    row(
        f"  generated code, all {s[variants[0]]['generated_functions']} functions",
        [s[v]["generated_all"].get("text", 0) for v in variants],
    )
    row(
        f"  linked in this firmware ({s[variants[0]]['firmware_set_functions']} functions)",
        [s[v]["firmware_set_text"] for v in variants],
    )
    row(
        f"  controller set: {s[variants[0]]['controller']} + observer",
        [s[v]["controller_set_text"] for v in variants],
        f"target <= {t['text_bytes']}",
    )
    row("  runtime library it pulls in (libm, libc)", [s[v]["runtime_library"].get("text", 0) for v in variants])
    row(
        "  generated code data + bss",
        [s[v]["generated_all"].get("data", 0) + s[v]["generated_all"].get("bss", 0) for v in variants],
    )
    row(
        "  runtime library data + bss",
        [s[v]["runtime_library"].get("data", 0) + s[v]["runtime_library"].get("bss", 0) for v in variants],
    )
    st = {v: figs[v]["stack"] for v in variants}
    row("stack bytes:", [""] * len(variants))
    row(
        "  deepest -fstack-usage frame (static)",
        [f"{st[v]['deepest_static_bytes']}" for v in variants],
        f"({st[variants[0]]['deepest_static']})",
    )
    row(
        "  deepest measured incl. libm (painted)",
        [f"{st[v]['deepest_measured_bytes']}" for v in variants],
        f"({st[variants[0]]['deepest_measured']}); target <= {t['stack_bytes']}",
    )
    ins = {v: figs[v]["instructions"]["per_label"] for v in variants}
    step = {v: ins[v]["control_step"] for v in variants}
    row("instructions per full controller step:", [""] * len(variants))
    row(
        "  median over the recorded steps",
        [f"{step[v]['median']:.0f}" for v in variants],
        f"target <= {t['step_instructions']}",
    )
    row("  min .. max", [f"{step[v]['min']}..{step[v]['max']}" for v in variants])
    row("  of which in libm (median)", [f"{step[v]['runtime_median']:.0f}" for v in variants])
    row(
        "  = loop budget used at 10 kHz, 168 MHz",
        [f"{step[v]['median'] * LOOP_HZ / CLOCK_HZ:.0%}" for v in variants],
        "(if 1 instruction = 1 cycle)",
    )
    lines.append("")
    lines.append(
        "per generated function: instructions per call, median (of which libm) | -fstack-usage frame | "
        "measured stack incl. libm | text bytes"
    )
    lines.append(f"  {'':30s}" + "".join(f"{v:>36s}" for v in variants))
    for lab in ins[variants[0]]:
        cells = []
        for v in variants:
            i = ins[v][lab]
            fns = {
                "control_step": (s[v]["controller"], "observer_step_sc"),
                "observer_step_sc (derived)": ("observer_step_sc",),
            }.get(lab, (lab,))
            frames = [st[v]["static_frames"][f] for f in fns if f in st[v]["static_frames"]]
            frame = max(frames) if frames else ""
            texts = [s[v]["per_function_text"][f] for f in fns if f in s[v]["per_function_text"]]
            text = sum(texts) if texts else ""
            cells.append(
                f"{i['median']:>7.0f} ({i['runtime_median']:>4.0f}) | {frame!s:>4} | "
                f"{st[v]['measured'].get(lab, ''):>4} | {text!s:>5}"
            )
        lines.append(f"  {lab:30s}" + "".join(f"{c:>36s}" for c in cells))
    lines.append("")
    for v in variants:
        lines.append(f"arm-none-eabi-size ({v}):")
        lines.extend("  " + x for x in s[v]["size_tool"].splitlines())
    return "\n".join(lines)
