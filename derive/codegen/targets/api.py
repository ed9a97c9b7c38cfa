"""The robot's API manifest: what every other target's code contains, as data.

Two files per robot, printed from the spec and nothing else:

- ``api/<robot>.json``: the functions (C names, every argument with shape,
  unit, labels and whether it lives in the observer state; which have batch
  and ``_sc`` entry points; regularisers and their defaults), the parameter
  layout (the flat vector CasADi takes and the C struct's fields, with the
  robot file's values), the observer state, the controller table, and the
  cffi declarations of the C header. The simulator, the firmware driver and
  the tests read this instead of keeping their own lists.
- ``c/<robot>_api.h``: the same tables as C X-macros, for C code that is
  compiled against the generated module (the simulator's loop, the firmware).

Adding a function to the spec adds it here; nothing downstream lists them.
"""

from __future__ import annotations

import json
import re

from ... import regressor
from ..sincos_inputs import SUFFIX, sincos_functions
from ..spec import Arg, FunctionSpec, ModuleSpec

TEMPLATES = (("c/api.h.j2", "c/{robot}_api.h"),)
MANIFEST = "api/{robot}.json"
FORMAT = 1

_UNIT = re.compile(r"\(([^()]*)\)\s*$")


def unit_of(doc: str) -> str:
    """The unit written last in an argument's doc, '(N m)' -> 'N m'; '' when none is."""
    m = _UNIT.search(doc)
    return m.group(1) if m else ""


def _arg(arg: Arg) -> dict:
    return {
        "name": arg.name,
        "shape": list(arg.shape),
        "size": arg.size,
        "unit": unit_of(arg.doc),
        "doc": arg.doc,
        "labels": list(arg.labels),
        "in_state": arg.in_state,
    }


def _function(module: ModuleSpec, fn: FunctionSpec, sincos: set[str], prototypes: dict[str, str]) -> dict:
    return {
        "name": fn.name,
        "c_name": f"{module.robot}_{fn.name}",
        "doc": fn.doc,
        "inputs": [_arg(a) for a in fn.inputs],
        "outputs": [_arg(a) for a in fn.outputs],
        "regularisers": [{"arg": r.arg, "default": r.default, "how": r.how} for r in fn.regularisers],
        "uses_state": fn.uses_state,
        "controller": fn.controller,
        "c_prototype": prototypes[f"{module.robot}_{fn.name}"],
        "batch": f"{module.robot}_{fn.name}_batch",
        "sincos": f"{module.robot}_{fn.name}{SUFFIX}" if fn.name in sincos else None,
    }


def param_layout(module: ModuleSpec) -> list[dict]:
    """The parameter groups in the order of the flat vector (CasADi's ``params``,
    the simulator's params array) and of the C struct: offset, count, values."""
    groups: dict[str, list] = {}
    for f in module.params:
        groups.setdefault(f.group, []).append(f)
    docs = dict(module.param_groups) | {"gravity": module.gravity_doc}
    out, offset = [], 0
    for group, fields in groups.items():
        scalar = fields[0].index is None
        out.append(
            {
                "name": group,
                "offset": offset,
                "count": len(fields),
                "scalar": scalar,
                "doc": docs[group],
                "unit": unit_of(docs[group]),
                "symbols": [f.symbol.name for f in fields],
                "values": [float(f.value) for f in fields],
                "exact": [str(f.value) for f in fields],
            }
        )
        offset += len(fields)
    return out


def observer_state(module: ModuleSpec) -> list[dict]:
    """The observer state struct's fields, in order (those the stateful functions hold)."""
    fields: dict[str, int] = {}
    for fn in module.functions:
        for a in fn.inputs + fn.outputs:
            if a.in_state:
                fields.setdefault(a.name, a.size)
    return [{"name": name, "count": count} for name, count in fields.items()]


def controllers(module: ModuleSpec) -> list[dict]:
    """Code 0 is no controller (tau = 0); the spec's controllers follow in its order."""
    table = [{"code": 0, "name": "none", "function": None, "inputs": [], "task": None}]
    for fn in module.functions:
        if fn.controller:
            task = None if fn.task is None else {"function": fn.task[0], "zero": list(fn.task[1])}
            table.append(
                {
                    "code": len(table),
                    "name": fn.name,
                    "function": fn.name,
                    "inputs": [a.name for a in fn.inputs],
                    "task": task,
                }
            )
    return table


def cdef(module: ModuleSpec, c_context: dict) -> str:
    """The C header's types and prototypes (plain, batch, _sc) for cffi; {REAL} stands for the scalar type."""
    r = module.robot
    lines = [f"typedef {{REAL}} {r}_real;", "typedef struct {"]
    lines += [f"    {line}" for line in c_context["param_fields"]]
    lines += [f"}} {r}_params;", "typedef struct {"]
    lines += [f"    {line}" for line in c_context["state_fields"]]
    lines += [f"}} {r}_observer_state;", f"void {r}_params_default({r}_params *p);"]
    lines += [f["prototype"] + ";" for f in c_context["functions"]]
    lines += [f["batch_prototype"] + ";" for f in c_context["functions"]]
    lines += [f["prototype"] + ";" for f in c_context["sincos_functions"]]
    return "\n".join(lines) + "\n"


def identification(module: ModuleSpec) -> dict | None:
    """theta's layout, the robot file's theta and the base parameters (docs/identification.md)."""
    ident = module.identification
    if ident is None:
        return None
    base = ident.base
    names = ident.names
    return {
        "parameters": [
            {"name": nm, "unit": u, "meaning": mean, "value": str(v)}
            for nm, u, mean, v in zip(names, ident.units, ident.meanings, ident.values)
        ],
        "torque": regressor.TORQUE_MODEL,
        "base": {
            "count": base.count,
            "names": list(base.names),
            "pivots": [names[j] for j in base.pivots],
            "expressions": [regressor.base_expression_text(base, names, b) for b in range(base.count)],
            "K": [[str(v) for v in row] for row in base.k_exact],  # exact fractions: "3", "-1/9"
        },
    }


def manifest(module: ModuleSpec, c_context: dict) -> dict:
    sincos = {fn.name for fn, _ in sincos_functions(module)}
    prototypes = {f["name"]: f["prototype"] for f in c_context["functions"]}
    r = module.robot
    return {
        "format": FORMAT,
        "robot": r,
        "dof": module.n,
        "source": module.source,
        "files": {
            "c_header": f"c/{r}.h",
            "c_source": f"c/{r}.c",
            "c_batch_header": f"c/{r}_batch.h",
            "c_batch_source": f"c/{r}_batch.c",
            "c_check": f"c/{r}_check.c",
            "c_api_header": f"c/{r}_api.h",
            "numpy": f"python/{r}.py",
            "bindings": f"python/{r}_c.py",
            "casadi": f"casadi/{r}_casadi.py",
            "casadi_functions": f"casadi/{r}",
        },
        "c": {
            "real": f"{r}_real",
            "real_macro": f"{r.upper()}_REAL",
            "fold_macro": f"{r.upper()}_FOLD_PARAMS",
            "params": f"{r}_params",
            "observer_state": f"{r}_observer_state",
            "params_default": f"{r}_params_default",
            "dof_macro": f"{r.upper()}_DOF",
        },
        "params": param_layout(module),
        "param_count": len(module.params),
        "observer_state": observer_state(module),
        "controllers": controllers(module),
        "identification": identification(module),
        "functions": [_function(module, fn, sincos, prototypes) for fn in module.functions],
        "cdef": cdef(module, c_context),
    }


def manifest_text(data: dict) -> str:
    """The manifest (from manifest()) as written: sorted nowhere, ordered as the spec, so byte-identical on
    every regeneration."""
    return json.dumps(data, indent=1, ensure_ascii=False) + "\n"


def context(module: ModuleSpec, data: dict) -> dict:
    """The X-macro header's printed lines, from the manifest (manifest()) of module."""
    macro = module.robot.upper()
    arrays = [f"X({g['name']}, {g['count']}, {g['offset']})" for g in data["params"] if not g["scalar"]]
    scalars = [f"X({g['name']}, {g['offset']})" for g in data["params"] if g["scalar"]]
    functions = [f"X({f['name']})" for f in data["functions"]]
    sc = [f"X({f['name']}{SUFFIX})" for f in data["functions"] if f["sincos"]]
    table, args = [], []
    for c in data["controllers"][1:]:
        table.append(f"X({c['code']}, {c['name']}, {c['name'].upper()})")
        args.append((f"CONTROLLER_ARGS_{c['name']}(X)", [f"X({a})" for a in c["inputs"]]))
    tasks = [
        (
            f"X({c['name']}, {c['task']['function']})",
            f"{macro}_CONTROLLER_TASK_ZERO_{c['name']}(X)",
            [f"X({z})" for z in c["task"]["zero"]],
        )
        for c in data["controllers"][1:]
        if c["task"]
    ]
    return {
        "robot": module.robot,
        "macro": macro,
        "source": module.source,
        "dof": str(module.n),
        "param_count": str(data["param_count"]),
        "param_arrays": arrays,
        "param_scalars": scalars,
        "functions": functions,
        "sincos_functions": sc,
        "controllers": table,
        "controller_count": str(len(data["controllers"])),
        "controller_args": args,
        "controller_tasks": tasks,
    }
