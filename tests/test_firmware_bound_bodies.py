"""The firmware's rounding bound is computed for the bodies the C was printed from.

- The controller step's bound (label control_step) is that of the `_sc` entry
  point the driver runs (derive.codegen.sincos_inputs.lower_sincos: no libm
  call, sin_q and cos_q as inputs, entering with sinf/cosf's 1 ulp), bit for
  bit: a bound wired to the plain complete_control body fails here.
- firmware.check.body_problems compares each bounded body's op count with
  the generated header's comment: none differ for the report's arm, and a
  header whose count for complete_control_sc was changed is named in one line.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import sympy as sp

from firmware import check
from firmware.record_inputs import Recording, load_recording
from firmware.rounding_bound import bound_call, bound_driver_outputs, lowered_body

ROOT = Path(__file__).resolve().parents[1]
ROBOT_FILE = str(ROOT / "robots" / "planar3.yaml")
API = ROOT / "generated" / "api" / "arm3.json"
RECORDING = ROOT / "build" / "firmware" / "recording" / "recording.npz"


def _short_recording(steps: int = 12) -> Recording:
    rec = load_recording(RECORDING)
    return Recording(
        rec.dof, rec.source, {k: v[:steps] for k, v in rec.arrays.items()}, rec.calls, rec.controller, rec.scalars
    )


def test_the_control_step_is_bounded_on_the_sc_body_the_driver_runs():
    rec = _short_recording()
    assert rec.controller == "complete_control"
    fn, body = lowered_body(ROBOT_FILE, "complete_control_sc", False)
    names = [a.name for a in fn.inputs]
    assert names[:2] == ["sin_q", "cos_q"], names
    trig = [e for _, x in body.temps for e in sp.preorder_traversal(x) if isinstance(e, (sp.sin, sp.cos))]
    assert body.calls == 0 and not trig, f"the _sc body still calls libm: {trig[:3]}"
    step = bound_driver_outputs(rec, ROBOT_FILE, folded=False)["control_step"]
    sc, _ = bound_call(ROBOT_FILE, "complete_control_sc", False, rec.arrays, rec.steps)
    sc_bound = np.stack([b.e for b in sc], axis=1)
    assert np.array_equal(step.bounds, sc_bound), "control_step is not bounded on complete_control_sc's body"


def test_bound_bodies_have_the_generated_headers_op_counts(tmp_path):
    rec = _short_recording(2)
    api = check.load_manifest(API)
    assert check.body_problems(api, API, ROBOT_FILE, rec) == []
    (tmp_path / "api").mkdir()
    (tmp_path / "c").mkdir()
    shutil.copy(API, tmp_path / "api" / "arm3.json")
    header = (ROOT / "generated" / "c" / "arm3.h").read_text()
    start = header.index(" * arm3_complete_control_sc:")
    at = header.index(" * ops: ", start)
    end = header.index(" with parameters", at)
    ops = int(header[at + len(" * ops: ") : end])
    (tmp_path / "c" / "arm3.h").write_text(header[:at] + f" * ops: {ops + 1}" + header[end:])
    problems = check.body_problems(api, tmp_path / "api" / "arm3.json", ROBOT_FILE, rec)
    assert len(problems) == 1 and "arm3_complete_control_sc" in problems[0] and "\n" not in problems[0], problems
