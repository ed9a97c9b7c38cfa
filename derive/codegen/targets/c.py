"""C99 target: which templates to render, and the printed strings they receive.

Each function gets two bodies from one spec: robot parameters read from
``const PREFIX_params *p``, and (under -DPREFIX_FOLD_PARAMS) the robot file's
values folded in as constants before CSE. All used inputs are loaded into
named locals first and outputs are written last, so an output array may alias
an input and the observer state is updated in place safely.
"""

from __future__ import annotations

import sympy as sp

from ..cse import Lowered
from ..printers.c import CPrinter, is_condition
from ..printers.literals import real_literal
from ..sincos_inputs import TRIG_FORM, lower_sincos, sincos_functions
from ..spec import Arg, FunctionSpec, ModuleSpec

TEMPLATES = (
    ("c/header.h.j2", "c/{robot}.h"),
    ("c/source.c.j2", "c/{robot}.c"),
    ("c/batch.h.j2", "c/{robot}_batch.h"),
    ("c/batch.c.j2", "c/{robot}_batch.c"),
    ("c/check.c.j2", "c/{robot}_check.c"),
)
LABELS_PER_LINE = 4
STATE_ARG = "s"


def _c_size(arg: Arg) -> int:
    return max(arg.size, 1)


def _label_lines(arg: Arg) -> list[str]:
    per_line = arg.shape[1] if len(arg.shape) == 2 else LABELS_PER_LINE
    items = [f"[{i}] {label}" for i, label in enumerate(arg.labels)]
    return ["  ".join(items[i : i + per_line]) for i in range(0, len(items), per_line)]


def _trig_text(lowered: Lowered) -> str:
    if lowered.trig == TRIG_FORM:
        given = "sin/cos of each joint from sin_q, cos_q, sums by angle addition"
        if lowered.calls == 0:
            return f"no libm call ({given})"
        return f"{given}; {lowered.calls} further sin/cos argument{'s' if lowered.calls > 1 else ''} from libm"
    if lowered.calls == 0:
        return "none"
    how = (
        "sin/cos of each joint angle, sums by angle addition"
        if lowered.trig == "joint"
        else "sin/cos of the angle sums"
    )
    return f"{lowered.calls} sin/cos argument{'s' if lowered.calls > 1 else ''} ({how})"


def _shape_text(arg: Arg) -> str:
    if len(arg.shape) == 2:
        return f", row-major {arg.shape[0]} x {arg.shape[1]}"
    return ""


class CFunctionPrinter:
    def __init__(self, module: ModuleSpec):
        self.module = module
        self.prefix = module.robot
        self.macro = module.robot.upper()
        self.real = f"{module.robot}_real"
        self.printer = CPrinter(self.macro)
        self.params_by_symbol = {f.symbol: f for f in module.params}

    # signature ------------------------------------------------------------
    def parameters(self, fn: FunctionSpec) -> list[str]:
        out = []
        for arg in fn.inputs:
            if arg.in_state:
                continue
            if arg.is_scalar:
                out.append(f"{self.real} {arg.name}")
            else:
                out.append(f"const {self.real} {arg.name}[{arg.size}]")
        out.append(f"const {self.prefix}_params *p")
        if fn.uses_state:
            out.append(f"{self.prefix}_observer_state *{STATE_ARG}")
        else:
            out.extend(f"{self.real} {arg.name}[{_c_size(arg)}]" for arg in fn.outputs)
        return out

    def prototype(self, fn: FunctionSpec) -> str:
        return f"void {self.prefix}_{fn.name}({', '.join(self.parameters(fn))})"

    def doc_lines(self, fn: FunctionSpec, with_params: Lowered, folded: Lowered) -> list[str]:
        lines = [f"{self.prefix}_{fn.name}: {fn.doc}", ""]
        for arg in fn.inputs:
            where = f"{STATE_ARG}->{arg.name}" if arg.in_state else arg.name
            kind = "in" if arg.is_scalar else "in"
            size = "" if arg.is_scalar else f"[{arg.size}]"
            lines.append(f"{kind:<6s}{where}{size}: {arg.doc}{_shape_text(arg)}")
            if not arg.is_scalar:
                lines.extend(f"          {line}" for line in _label_lines(arg))
        lines.append(f"in    p: robot parameters (ignored with {self.macro}_FOLD_PARAMS, may then be NULL)")
        for arg in fn.outputs:
            where = f"{STATE_ARG}->{arg.name}" if arg.in_state else arg.name
            lines.append(f"out   {where}[{_c_size(arg)}]: {arg.doc}{_shape_text(arg)}")
            lines.extend(f"          {line}" for line in _label_lines(arg))
        for reg in fn.regularisers:
            lines.append(f"regularised by {reg.arg}: {reg.how}")
        lines.append(
            f"ops: {with_params.ops} with parameters from p, {folded.ops} with {self.macro}_FOLD_PARAMS "
            f"(SymPy count_ops after CSE); {with_params.printed_ops} / {folded.printed_ops} "
            f"counting each literal once, as printed"
        )
        trig = _trig_text(with_params)
        folded_trig = _trig_text(folded)
        lines.append(f"trig: {trig}" if trig == folded_trig else f"trig: {trig}; folded: {folded_trig}")
        return lines

    # body -----------------------------------------------------------------
    def body(self, fn: FunctionSpec, lowered: Lowered, folded: bool) -> list[str]:
        used = lowered.symbols_used()
        lines = []
        for arg in fn.inputs:
            if arg.is_scalar:
                if arg.values[0] not in used:
                    lines.append(f"(void){arg.name};")
                continue
            source = f"{STATE_ARG}->{arg.name}" if arg.in_state else arg.name
            loaded = [(i, sym) for i, sym in enumerate(arg.values) if sym in used]
            if not loaded and not arg.in_state:
                lines.append(f"(void){arg.name};")
            for i, sym in loaded:
                lines.append(f"const {self.real} {sym.name} = {source}[{i}];")
        param_loads = []
        for f in self.module.params:
            if f.symbol in used:
                field = f.group if f.index is None else f"{f.group}[{f.index}]"
                param_loads.append(f"const {self.real} {f.symbol.name} = p->{field};")
        if folded or not param_loads:
            lines.append("(void)p;")
        lines.extend(param_loads)
        for sym, expr in lowered.temps:
            ctype = "int" if is_condition(expr) else self.real
            lines.append(f"const {ctype} {sym.name} = {self.printer.doprint(expr)};")
        for arg, values in zip(fn.outputs, lowered.outputs):
            target = f"{STATE_ARG}->{arg.name}" if arg.in_state else arg.name
            for i, x in enumerate(values):
                lines.append(f"{target}[{i}] = {self.printer.doprint(sp.sympify(x))};")
        return lines


# Locals of the chunked batch loop (templates/c/batch.c.j2); no argument may share them.
CHUNK_LOCALS = ("count", "start", "n", "k")


def _caller_entry(arg: Arg, e: int) -> str:
    """Entry e of state start + k in the caller's batch array (or observer states)."""
    if arg.in_state:
        return f"{STATE_ARG}[start + k].{arg.name}[{e}]"
    if arg.is_scalar:
        return f"{arg.name}[start + k]"
    return f"{arg.name}[{_c_size(arg)} * (start + k) + {e}]"


def chunked_batch(cp: CFunctionPrinter, fn: FunctionSpec) -> dict:
    """The SIMD batch path's printed lines: chunk arrays [entry][state] for the
    array inputs, the observer state and the outputs (chunk_decls); the inputs
    copied in (chunk_load); per state k of the chunk, the call on locals and
    their copy into the output chunk arrays (chunk_state); those back into the
    caller's row-major arrays (chunk_copy).

    Every array input goes through a chunk array, so the vectorised loop reads
    only unit-stride rows: GCC does not vectorise strided loads of 9 entries
    per state (K_p, D_null), and where a function skips an entry (mass_matrix
    reads q2, q3 but not q1) it peels iterations off the vector loop so as not
    to read past the group, evaluating them with scalar sin/cos."""
    names = {a.name for a in fn.inputs} | {a.name for a in fn.outputs} | {"p", STATE_ARG}
    chunked_inputs = [a for a in fn.inputs if a.in_state or not a.is_scalar]
    own = {a.name: f"{a.name}_k" for a in fn.inputs + fn.outputs}
    chunk_in = {a.name: f"{a.name}_in" for a in chunked_inputs}
    chunk_out = {a.name: f"{a.name}_chunk" for a in fn.outputs}
    local = f"{STATE_ARG}_k"
    clashes = sorted(
        names & (set(CHUNK_LOCALS) | set(own.values()) | set(chunk_in.values()) | set(chunk_out.values()) | {local})
    )
    if clashes:
        raise ValueError(f"{fn.name}: argument names {clashes} clash with the batch loop's locals")
    decls = [f"{cp.real} {chunk_in[a.name]}[{a.size}][{cp.macro}_BATCH_CHUNK];" for a in chunked_inputs]
    decls += [f"{cp.real} {chunk_out[a.name]}[{_c_size(a)}][{cp.macro}_BATCH_CHUNK];" for a in fn.outputs]
    load = [f"{chunk_in[a.name]}[{e}][k] = {_caller_entry(a, e)};" for a in chunked_inputs for e in range(a.size)]
    state, call = [], []
    for arg in fn.inputs:
        if arg.in_state:
            continue
        if arg.is_scalar:  # count consecutive values: unit stride already
            call.append(f"{arg.name}[start + k]")
            continue
        state.append(f"{cp.real} {own[arg.name]}[{arg.size}];")
        state.extend(f"{own[arg.name]}[{e}] = {chunk_in[arg.name]}[{e}][k];" for e in range(arg.size))
        call.append(own[arg.name])
    call.append("p")
    if fn.uses_state:
        state.append(f"{cp.prefix}_observer_state {local};")
        state.extend(
            f"{local}.{a.name}[{e}] = {chunk_in[a.name]}[{e}][k];"
            for a in chunked_inputs
            if a.in_state
            for e in range(a.size)
        )
        call.append(f"&{local}")
        results = {a.name: f"{local}.{a.name}" for a in fn.outputs}
    else:
        state.extend(f"{cp.real} {own[a.name]}[{_c_size(a)}];" for a in fn.outputs)
        call.extend(own[a.name] for a in fn.outputs)
        results = {a.name: own[a.name] for a in fn.outputs}
    state.append(f"{cp.prefix}_{fn.name}({', '.join(call)});")
    state.extend(
        f"{chunk_out[a.name]}[{e}][k] = {results[a.name]}[{e}];" for a in fn.outputs for e in range(_c_size(a))
    )
    copy = [f"{_caller_entry(a, e)} = {chunk_out[a.name]}[{e}][k];" for a in fn.outputs for e in range(_c_size(a))]
    return {"chunk_decls": decls, "chunk_load": load, "chunk_state": state, "chunk_copy": copy}


def _argument_names(fn: FunctionSpec) -> list[str]:
    """The names CFunctionPrinter.parameters declares, in order (to forward a call)."""
    names = [arg.name for arg in fn.inputs if not arg.in_state] + ["p"]
    return names + ([STATE_ARG] if fn.uses_state else [arg.name for arg in fn.outputs])


def _function_entry(cp: CFunctionPrinter, fn: FunctionSpec, with_params: Lowered, folded: Lowered) -> dict:
    """Name, header comment, prototype and both bodies of one emitted function."""
    return {
        "name": f"{cp.prefix}_{fn.name}",
        "doc": cp.doc_lines(fn, with_params, folded),
        "prototype": cp.prototype(fn),
        "body_params": cp.body(fn, with_params, folded=False),
        "body_folded": cp.body(fn, folded, folded=True),
        "vector_trig_call": None,  # set by context() for a plain entry with an _sc twin
    }


def context(module: ModuleSpec, lowered: dict[str, tuple[Lowered, Lowered]]) -> dict:
    """Template context: printed strings only. lowered[name] = (with params, folded)."""
    cp = CFunctionPrinter(module)
    functions = []
    for fn in module.functions:
        with_params, folded = lowered[fn.name]
        batch_params = ["size_t count"]
        batch_calls = []
        for arg in fn.inputs:
            if arg.in_state:
                continue
            batch_params.append(f"const {cp.real} *{arg.name}")
            batch_calls.append(f"{arg.name}[i]" if arg.is_scalar else f"{arg.name} + {arg.size} * i")
        batch_params.append(f"const {cp.prefix}_params *p")
        batch_calls.append("p")
        if fn.uses_state:
            batch_params.append(f"{cp.prefix}_observer_state *{STATE_ARG}")
            batch_calls.append(f"{STATE_ARG} + i")
        else:
            for arg in fn.outputs:
                batch_params.append(f"{cp.real} *{arg.name}")
                batch_calls.append(f"{arg.name} + {_c_size(arg)} * i")
        functions.append(
            {
                **_function_entry(cp, fn, with_params, folded),
                "batch_prototype": f"void {cp.prefix}_{fn.name}_batch({', '.join(batch_params)})",
                "batch_call": f"{cp.prefix}_{fn.name}({', '.join(batch_calls)});",
                **chunked_batch(cp, fn),
            }
        )
    sincos = []
    by_name = {f["name"]: f for f in functions}
    for fn, variant in sincos_functions(module):
        # -D<R>_VECTOR_TRIG: the plain entry takes its joints' sin/cos from one vector call, then runs this body.
        by_name[f"{cp.prefix}_{fn.name}"]["vector_trig_call"] = (
            f"{cp.prefix}_{variant.name}({', '.join(['sin_q', 'cos_q'] + _argument_names(fn))});"
        )
        with_params, folded = lowered[fn.name]
        with_params = lower_sincos(module, fn, variant, False, with_params)
        folded = lower_sincos(module, fn, variant, True, folded)
        sincos.append(_function_entry(cp, variant, with_params, folded))
    defaults = []
    for f in module.params:
        field = f.group if f.index is None else f"{f.group}[{f.index}]"
        defaults.append(f"p->{field} = {cp.macro}_LIT({real_literal(f.value)});")
    n = module.n
    return {
        "robot": module.robot,
        "macro": cp.macro,
        "real": cp.real,
        "source": module.source,
        "dof": str(n),
        "param_fields": [f"{cp.real} {group}[{n}];   /* {doc} */" for group, doc in module.param_groups]
        + [f"{cp.real} gravity;     /* g0 (m/s^2), along {module.gravity_axis} */"],
        "param_defaults": defaults,
        "state_fields": [
            f"{cp.real} sigma[{n}];    /* p(0) + integral of (tau + C^T dq - g + tau_hat) dt (N m s) */",
            f"{cp.real} tau_hat[{n}];  /* external torque estimate (N m) */",
        ],
        "functions": functions,
        "sincos_functions": sincos,
        "checks": check_context(module),
    }


# ------------------------------------------------------------ the checker

# How the robustness checker samples each input (see templates/c/check.c.j2).
CHECK_KIND = {
    "q": "CHECK_ANGLE",
    "lam": "CHECK_REGULARISER",
    "eps": "CHECK_REGULARISER",
    "k_s": "CHECK_POSITIVE",
    "m_threshold": "CHECK_THRESHOLD",
    "dt": "CHECK_STEP",
}


def check_context(module: ModuleSpec) -> list[dict]:
    """Per function: declarations, input filling, the call and the output checks."""
    cp = CFunctionPrinter(module)
    out = []
    variants = [variant for _, variant in sincos_functions(module)]
    for fn in list(module.functions) + variants:
        decls, fills, checks, call = [], [], [], []
        derived = []  # _sc variants: sin_q, cos_q from the sampled q (a matching pair)
        for arg in fn.inputs:
            kind = CHECK_KIND.get(arg.name, "CHECK_BOUNDED")
            if arg.in_state:
                fills.append(f"fill(&rng, s.{arg.name}, {arg.size}, {kind}, &nonfinite);")
                continue
            decls.append(f"{cp.real} {arg.name}[{max(arg.size, 1)}];")
            if arg.name in ("sin_q", "cos_q"):
                derived.append(
                    f"for (j = 0; j < {arg.size}; ++j) {arg.name}[j] = ({cp.real}){arg.name[:3]}((double)q[j]);"
                )
            else:
                fills.append(f"fill(&rng, {arg.name}, {max(arg.size, 1)}, {kind}, &nonfinite);")
            call.append(f"{arg.name}[0]" if arg.is_scalar else arg.name)
        if derived:
            decls.append("int j;")
            fills.extend(derived)
        call.append("pp")
        if fn.uses_state:
            call.append("&s")
            for arg in fn.outputs:
                checks.append(f"bad += check_finite(s.{arg.name}, {arg.size});")
        else:
            for arg in fn.outputs:
                decls.append(f"{cp.real} {arg.name}[{_c_size(arg)}];")
                call.append(arg.name)
                checks.append(f"bad += check_finite({arg.name}, {_c_size(arg)});")
        out.append(
            {
                "name": f"{cp.prefix}_{fn.name}",
                "decls": decls,
                "fills": fills,
                "call": f"{cp.prefix}_{fn.name}({', '.join(call)});",
                "checks": checks,
                "uses_state": fn.uses_state,
            }
        )
    return out
