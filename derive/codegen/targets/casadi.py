"""CasADi target: a Python module that builds every function as an SX
Function (with CasADi's own CSE on), plus each one saved with Function.save.

Inputs are the spec's inputs followed by ``params`` (the robot parameters as
one vector: l1..ln, m1..mn, r1..rn, I1..In, g0), since CasADi functions have
no default arguments; the module's PARAMS_DEFAULT holds the robot file's values.
"""

from __future__ import annotations

from pathlib import Path

import sympy as sp

from armgen.modules import import_generated

from ..cse import Lowered
from ..printers.casadi import CasadiPrinter
from ..printers.literals import real_literal
from ..spec import Arg, FunctionSpec, ModuleSpec

TEMPLATES = (("casadi/functions.py.j2", "casadi/{robot}_casadi.py"),)


def _index(arg: Arg, flat: int) -> str:
    if len(arg.shape) == 2:
        return f"[{flat // arg.shape[1]}, {flat % arg.shape[1]}]"
    return f"[{flat}]"


def _sym(arg: Arg) -> str:
    dims = "".join(f", {d}" for d in arg.shape)
    return f'casadi.SX.sym("{arg.name}"{dims})'


def _body(fn: FunctionSpec, lowered: Lowered, module: ModuleSpec, printer: CasadiPrinter) -> list[str]:
    lines = [f"{arg.name} = {_sym(arg)}" for arg in fn.inputs]
    lines.append(f'params = casadi.SX.sym("params", {len(module.params)})')
    for k, f in enumerate(module.params):
        lines.append(f"{f.symbol.name} = params[{k}]")
    for arg in fn.inputs:
        if arg.shape:
            lines.extend(f"{sym.name} = {arg.name}{_index(arg, i)}" for i, sym in enumerate(arg.values))
    for sym, expr in lowered.temps:
        lines.append(f"{sym.name} = {printer.doprint(expr)}")
    outs = []
    for arg, values in zip(fn.outputs, lowered.outputs):
        name = f"{arg.name}_out"
        outs.append(name)
        dims = ", ".join(str(d) for d in (arg.shape + (1,) if len(arg.shape) == 1 else arg.shape or (1, 1)))
        lines.append(f"{name} = casadi.SX({dims})")
        for i, x in enumerate(values):
            idx = _index(arg, i) if arg.shape else "[0]"
            lines.append(f"{name}{idx} = {printer.doprint(sp.sympify(x))}")
    names_in = ", ".join(f'"{a.name}"' for a in fn.inputs) + ', "params"'
    # An updated state keeps its name with _next: CasADi needs distinct IO names.
    input_names = {a.name for a in fn.inputs}
    names_out = ", ".join(f'"{a.name}_next"' if a.name in input_names else f'"{a.name}"' for a in fn.outputs)
    lines.append(
        f'return casadi.Function("{fn.name}", [{", ".join(a.name for a in fn.inputs)}, params], '
        f'[{", ".join(outs)}], [{names_in}], [{names_out}], {{"cse": True}})'
    )
    return lines


def context(module: ModuleSpec, lowered: dict[str, tuple[Lowered, Lowered]]) -> dict:
    printer = CasadiPrinter()
    return {
        "robot": module.robot,
        "source": module.source,
        "dof": str(module.n),
        "param_names": ", ".join(f'"{f.symbol.name}"' for f in module.params),
        "param_defaults": ", ".join(real_literal(f.value) for f in module.params),
        "functions": [
            {"name": fn.name, "doc": fn.doc, "body": _body(fn, lowered[fn.name][0], module, printer)}
            for fn in module.functions
        ],
    }


def save_functions(module_file: Path, folder: Path) -> list[str]:
    """Run the generated module and save every Function into folder/<name>.casadi."""
    return import_generated(module_file, f"_casadi_build_{module_file.stem}").save_all(folder)
