"""Op counts of the generated functions (SymPy count_ops after the joint CSE).

For each function and build (parameters from the struct / folded): the count
of the form the emitter keeps and of both trig forms (direct sin/cos of angle
sums; per-joint sin/cos with angle addition), with the number of distinct
sin/cos arguments (calls). For the parameter build, the ops in temporaries
that depend on robot parameters only (hoistable if parameters were
precomputed) are listed too.

    .venv/bin/python benchmarks/codegen/op_counts.py [robot file]
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

import sympy as sp

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from derive import derive_model, load_robot  # noqa: E402
from derive.codegen.cse import lower  # noqa: E402
from derive.codegen.dag import symbols_in  # noqa: E402
from derive.codegen.spec import build_spec  # noqa: E402


def parameter_only_ops(lowered, params: set) -> int:
    """count_ops of temporaries whose value depends on robot parameters alone."""
    pure: set = set()
    total = 0
    for sym, expr in lowered.temps:
        deps = symbols_in([expr])
        if deps and all(d in params or d in pure for d in deps):
            pure.add(sym)
            total += sp.count_ops(expr)
    return total


GIMPLE_ARITH = re.compile(r"^\s*\S+ = (-\S+|\S+ [-+*/] \S+);$")
GIMPLE_CALL = re.compile(r"^\s*\S+ = (__builtin_\w+|sinf?|cosf?|sqrtf?|sincosf?) \(")


def compiled_ops(source: Path, function: str, fold: bool = True) -> tuple[int, int]:
    """(arithmetic operations, math calls) of one function as GCC emits it:
    counted in GCC's optimised GIMPLE at -O2 (scalar, no vectoriser), after
    its own CSE and its sin+cos -> sincos fusion; an independent count of
    the generated C, not of our SymPy trees."""
    with tempfile.TemporaryDirectory() as tmp:
        dump = Path(tmp) / "dump.txt"
        flags = ["-DARM3_FOLD_PARAMS"] if fold else []
        subprocess.run(
            [
                "gcc",
                "-std=c99",
                "-O2",
                "-fno-tree-vectorize",
                *flags,
                f"-fdump-tree-optimized={dump}",
                f"-I{source.parent}",
                "-c",
                str(source),
                "-o",
                str(Path(tmp) / "out.o"),
            ],
            check=True,
        )
        lines = dump.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f";; Function {function} "))
    end = next(i for i in range(start, len(lines)) if lines[i] == "}")
    body = lines[start:end]
    return sum(bool(GIMPLE_ARITH.match(x)) for x in body), sum(bool(GIMPLE_CALL.match(x)) for x in body)


def simplify_cse_reference(module, fn) -> tuple[int, int]:
    """The issue's 'quick SymPy simplify + CSE' pipeline on the same folded
    M, C dq, g: simplify each entry, one cse, count_ops (exact literals, and
    with the literals as floats)."""
    values = module.param_values
    entries = [sp.simplify(sp.sympify(v).xreplace(values)) for out in fn.outputs for v in out.values]
    counts = []
    for exprs in (entries, [sp.N(e) for e in entries]):
        temps, reduced = sp.cse(exprs)
        counts.append(sum(sp.count_ops(v) for _, v in temps) + sum(sp.count_ops(r) for r in reduced))
    return counts[0], counts[1]


def main(robot_file: str) -> None:
    robot = load_robot(robot_file)
    module = build_spec(derive_model(robot.dof), robot)
    params = set(module.param_values)
    print(f"robot {robot.name} ({robot.dof} links): ops (calls) after CSE; 'kept' is what generated/ contains")
    print(
        f"{'function':30s} {'params kept':>12s} {'direct':>9s} {'joint':>9s} {'param-only':>10s} | "
        f"{'folded kept':>12s} {'direct':>9s} {'joint':>9s}"
    )
    for fn in module.functions:
        cells = []
        for fold in (False, True):
            kept = lower(fn, module, fold=fold)
            direct = lower(fn, module, fold=fold, trig="direct")
            joint = lower(fn, module, fold=fold, trig="joint")
            cells += [
                f"{kept.ops}({kept.calls}) {kept.trig[0]}",
                f"{direct.ops}({direct.calls})",
                f"{joint.ops}({joint.calls})",
            ]
            if not fold:
                cells.append(str(parameter_only_ops(kept, params)))
        print(
            f"{fn.name:30s} {cells[0]:>12s} {cells[1]:>9s} {cells[2]:>9s} {cells[3]:>10s} | "
            f"{cells[4]:>12s} {cells[5]:>9s} {cells[6]:>9s}"
        )
    fn = next(f for f in module.functions if f.name == "mass_coriolis_gravity")
    direct = lower(fn, module, fold=True, trig="direct")
    kept = lower(fn, module, fold=True)
    print(
        f"\nM + C dq + g (mass_coriolis_gravity), folded: {direct.ops} ops with direct trig ({direct.calls} sin/cos "
        f"arguments), {kept.ops} ops as emitted ({kept.trig} trig, {kept.calls} arguments); target <= 60"
    )
    print(
        f"  counting each literal once, as the C source prints it: {kept.printed_ops} ops as emitted "
        f"({direct.printed_ops} with direct trig)"
    )
    source = ROOT / "generated" / "c" / f"{robot.name}.c"
    if robot.name == "arm3" and source.exists():
        arith, calls = compiled_ops(source, "arm3_mass_coriolis_gravity")
        print(
            f"  compiled (gcc -O2 GIMPLE of generated/c/arm3.c, ARM3_FOLD_PARAMS): {arith} arithmetic operations "
            f"+ {calls} math calls = {arith + calls}"
        )
    exact, floated = simplify_cse_reference(module, fn)
    print(
        f"  the issue's 'SymPy simplify + CSE' pipeline on the same expressions, measured here: {exact} count_ops "
        f"({floated} with float literals)"
    )
    print(
        "references from the issue: SymPy simplify + CSE 67, sympy.physics.mechanics 102 (M and forcing), "
        "SymForce default 253"
    )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "robots/planar3.yaml")
