"""One generation prints each C body once: the Python bindings take their cffi declarations from
the C target's context instead of computing that context (every body printed, every _sc variant
lowered) a second time, which cost about 1.1 s of a 6.5 s generation.

The expected counts come from the spec: two bodies (parameters from p, folded) per function and
per _sc variant, and one sin/cos lowering per variant and body.
"""

from __future__ import annotations

import codegen_helpers as h

from derive import load_robot
from derive.codegen import generate as generate_module
from derive.codegen.sincos_inputs import sincos_functions
from derive.codegen.targets import c as c_target

KEEP = ("fk", "mass_matrix")  # both have an _sc variant; small enough to lower in a second


def _counting(calls, name, fn):
    def wrapped(*args, **kwargs):
        calls[name] += 1
        return fn(*args, **kwargs)

    return wrapped


def test_each_c_body_and_sincos_lowering_is_computed_once_per_generation(tmp_path, monkeypatch):
    """Counts CFunctionPrinter.body and lower_sincos over a whole generate(); fails (twice the
    counts) when another target recomputes the C context rather than receiving it."""
    calls = {"body": 0, "lower_sincos": 0}
    monkeypatch.setattr(c_target.CFunctionPrinter, "body", _counting(calls, "body", c_target.CFunctionPrinter.body))
    monkeypatch.setattr(c_target, "lower_sincos", _counting(calls, "lower_sincos", c_target.lower_sincos))
    seen = {}
    lower_all = generate_module.lower_all

    def lower_some(module):
        object.__setattr__(module, "functions", tuple(f for f in module.functions if f.name in KEEP))
        seen["module"] = module
        return lower_all(module)

    monkeypatch.setattr(generate_module, "lower_all", lower_some)

    generate_module.generate(load_robot(h.ARM3), tmp_path / "out")
    module = seen["module"]
    variants = len(sincos_functions(module))
    assert [f.name for f in module.functions] == list(KEEP) and variants == len(KEEP)
    expected = {"body": 2 * (len(module.functions) + variants), "lower_sincos": 2 * variants}
    assert calls == expected, f"C work per generation {calls}, expected {expected} (each computed once)"
    bindings = (tmp_path / "out" / "python" / "arm3_c.py").read_text()
    header = (tmp_path / "out" / "c" / "arm3_batch.h").read_text()
    for name in KEEP:
        assert f"void arm3_{name}_batch(" in bindings and f"void arm3_{name}_batch(" in header
