"""Python targets: the numpy module and the cffi bindings of the generated C.

Both expose the same names, argument order and shapes: inputs of shape
core or (..., core), outputs (..., core); robot parameters as the keyword
``params`` defaulting to the robot file's values; regularisers defaulted and
warned about when zero.
"""

from __future__ import annotations

import sympy as sp

from ..cse import Lowered
from ..printers.literals import real_literal
from ..printers.numpy import NumpyPrinter
from ..spec import Arg, FunctionSpec, ModuleSpec
from .api import cdef

TEMPLATES = (
    ("python/module.py.j2", "python/{robot}.py"),
    ("python/bindings.py.j2", "python/{robot}_c.py"),
)


def _tuple(items) -> str:
    items = [str(x) for x in items]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def _shape(arg: Arg) -> str:
    return _tuple(arg.shape)


def _index(arg: Arg, flat: int) -> str:
    if not arg.shape:
        return "[...]"
    if len(arg.shape) == 1:
        return f"[..., {flat}]"
    return f"[..., {flat // arg.shape[1]}, {flat % arg.shape[1]}]"


def _shape_doc(arg: Arg) -> str:
    core = " x ".join(str(d) for d in arg.shape) if arg.shape else "scalar"
    return f"(..., {', '.join(str(d) for d in arg.shape)})" if arg.shape else f"{core} or (...)"


def _signature(fn: FunctionSpec) -> str:
    defaults = {r.arg: r.default for r in fn.regularisers}
    parts = []
    for arg in fn.inputs:
        parts.append(f"{arg.name}={real_literal(defaults[arg.name])}" if arg.name in defaults else arg.name)
    parts.append("*")
    parts.append("params=None")
    return ", ".join(parts)


def _docstring(fn: FunctionSpec) -> list[str]:
    """Docstring lines after the first, indented for a function body."""
    lines = ["", "Inputs (a leading batch shape ... broadcasts):"]
    for arg in fn.inputs:
        lines.append(f"    {arg.name} {_shape_doc(arg)}: {arg.doc}")
    lines.append("    params: a Params (default: the robot file's values); its fields broadcast like the inputs")
    lines.append("Returns" + (" a tuple:" if len(fn.outputs) > 1 else ":"))
    for arg in fn.outputs:
        lines.append(f"    {arg.name} {_shape_doc(arg)}: {arg.doc}")
    for reg in fn.regularisers:
        lines.append(f"Regularised by {reg.arg} (default {real_literal(reg.default)}): {reg.how}.")
    return [f"    {line}" if line else "" for line in lines]


def _bindings_body(fn: FunctionSpec, robot: str) -> list[str]:
    """Broadcast, make contiguous, one C batch call (one per state when the parameters vary)."""
    lines = [f"{a.name} = self._contiguous({a.name}, batch, {_shape(a)})" for a in fn.inputs]
    inputs = [a.name for a in fn.inputs if not a.in_state]
    if fn.uses_state:
        lines.append(f"state = numpy.empty(batch + (2, {fn.outputs[0].shape[0]}), dtype=self.dtype)")
        for i, a in enumerate(a for a in fn.inputs if a.in_state):
            lines.append(f"state[..., {i}, :] = {a.name}")
        lines.append(f"self._call(self.lib.{robot}_{fn.name}_batch, batch, {_tuple(inputs)}, params, (state,), True)")
        outputs = [f"state[..., {i}, :]" for i in range(len(fn.outputs))]
    else:
        for a in fn.outputs:
            lines.append(f"{a.name} = numpy.empty(batch + {_shape(a)}, dtype=self.dtype)")
        outputs = [a.name for a in fn.outputs]
        lines.append(
            f"self._call(self.lib.{robot}_{fn.name}_batch, batch, {_tuple(inputs)}, params, {_tuple(outputs)}, False)"
        )
    lines.append(f"return {', '.join(outputs)}")
    return lines


def _numpy_body(fn: FunctionSpec, lowered: Lowered, module: ModuleSpec, printer: NumpyPrinter) -> list[str]:
    used = lowered.symbols_used()
    lines = []
    for f in module.params:
        if f.symbol in used:
            field = f"params.{f.group}" + ("" if f.index is None else f"[..., {f.index}]")
            lines.append(f"{f.symbol.name} = {field}")
    for arg in fn.inputs:
        for i, sym in enumerate(arg.values):
            if sym in used:
                lines.append(f"{sym.name} = {arg.name}{_index(arg, i) if arg.shape else ''}")
    for sym, expr in lowered.temps:
        lines.append(f"{sym.name} = {printer.doprint(expr)}")
    for arg, values in zip(fn.outputs, lowered.outputs):
        lines.append(f"{arg.name} = numpy.empty(batch + {_shape(arg)})")
        for i, x in enumerate(values):
            lines.append(f"{arg.name}{_index(arg, i)} = {printer.doprint(sp.sympify(x))}")
    return lines


def context(module: ModuleSpec, lowered: dict[str, tuple[Lowered, Lowered]], c_context: dict) -> dict:
    """Template context of both modules. ``c_context`` is the C target's context for the same
    module: the bindings' cffi declarations are the manifest's "cdef" (api.cdef), made of its printed
    structs and prototypes, taken as they are rather than printed (and the C bodies lowered) a second time."""
    printer = NumpyPrinter()
    functions = []
    for fn in module.functions:
        with_params, _ = lowered[fn.name]
        functions.append(
            {
                "name": fn.name,
                "signature": _signature(fn),
                "summary": fn.doc,
                "docstring": _docstring(fn),
                "checks": [
                    f"{arg.name} = _as_input({arg.name}, {_shape(arg)}, {fn.name!r}, {arg.name!r})" for arg in fn.inputs
                ]
                + [f"params = _as_params(params, {fn.name!r})"],
                "warnings": [f"_warn_if_zero({r.arg}, {fn.name!r}, {r.arg!r})" for r in fn.regularisers],
                "batch": f"batch = _batch_shape({fn.name!r}, "
                + "".join(f"({a.name!r}, {a.name}, {len(a.shape)}), " for a in fn.inputs)
                + "*_params_batch(params))",
                "body": _numpy_body(fn, with_params, module, printer),
                "returns": ", ".join(arg.name for arg in fn.outputs),
                "bindings_body": _bindings_body(fn, module.robot),
                "call": ", ".join([a.name for a in fn.inputs] + ["params=params"]),
            }
        )
    params: dict[str, list[str]] = {group: [] for group, _ in module.param_groups}
    gravity = None
    for f in module.params:
        if f.index is None:
            gravity = real_literal(f.value)
        else:
            params[f.group].append(real_literal(f.value))
    return {
        "robot": module.robot,
        "source": module.source,
        "dof": str(module.n),
        "param_defaults": [f"{group}={_tuple(values)}" for group, values in params.items()] + [f"gravity={gravity}"],
        "param_groups": [group for group, _ in module.param_groups],
        "functions": functions,
        "cdef": cdef(module, c_context),
    }
