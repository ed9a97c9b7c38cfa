"""The API manifest (api/<robot>.json) and its X-macro header (c/<robot>_api.h)
say what the generated code holds.

Oracles: the C compiler (a program built against <robot>.h with the X-macro
tables: an undeclared function, a wrong argument count or an array passed for
a scalar is a compile error under -Werror), the struct layout the compiler
gives (offsetof), the numpy module of the same robot (each controller called
with the table's argument order must give the numpy torque) and the CasADi
module's parameter vector.
"""

from __future__ import annotations

import json
import re
import subprocess

import codegen_helpers as h
import numpy as np
import pytest

from armgen.modules import import_generated

GEN = h.GENERATED
ROBOT = "arm3"
API = json.loads((GEN / "api" / f"{ROBOT}.json").read_text(encoding="utf-8"))
RNG_SEED = 1107


def test_manifest_lists_the_spec_functions_in_order_with_their_arguments():
    """Every spec function, in spec order, with its inputs' and outputs' names, shapes and labels: a function
    missing, reordered or with a wrong shape in the manifest shows here."""
    module = h.module_spec(h.ARM3)
    assert [f["name"] for f in API["functions"]] == [fn.name for fn in module.functions]
    for fn, entry in zip(module.functions, API["functions"]):
        for side in ("inputs", "outputs"):
            want = [(a.name, list(a.shape), list(a.labels), a.in_state) for a in getattr(fn, side)]
            got = [(a["name"], a["shape"], a["labels"], a["in_state"]) for a in entry[side]]
            assert got == want, f"{fn.name}: {side}"
        assert entry["controller"] == fn.controller, fn.name


def test_manifest_prototypes_are_the_headers():
    """Each function's C prototype, batch and _sc entry names appear in the generated headers as declared:
    a renamed or dropped C function is caught."""
    header = (GEN / "c" / f"{ROBOT}.h").read_text(encoding="utf-8")
    batch = (GEN / "c" / f"{ROBOT}_batch.h").read_text(encoding="utf-8")
    for f in API["functions"]:
        assert f["c_prototype"] + ";" in header, f["name"]
        assert re.search(rf"\b{f['batch']}\(", batch), f["batch"]
        if f["sincos"]:
            assert re.search(rf"\b{f['sincos']}\(", header), f["sincos"]


def test_parameter_layout_is_the_robot_files_and_casadis():
    """The flat parameter vector: groups in order with consecutive offsets, the robot file's values, and the
    same vector the CasADi module takes (PARAMS_DEFAULT); a reordered group or a wrong value fails."""
    robot = h.load_robot(h.ARM3)
    offset = 0
    for group in API["params"]:
        assert group["offset"] == offset, group["name"]
        offset += group["count"]
    assert offset == API["param_count"] == 4 * robot.dof + 1
    flat = [v for g in API["params"] for v in g["values"]]
    by_link = {
        name: [float(getattr(link, name)) for link in robot.links] for name in ("length", "mass", "com", "inertia")
    }
    want = by_link["length"] + by_link["mass"] + by_link["com"] + by_link["inertia"] + [float(robot.gravity)]
    assert flat == want
    casadi_module = import_generated(GEN / "casadi" / f"{ROBOT}_casadi.py")
    assert list(casadi_module.PARAMS_DEFAULT) == pytest.approx(flat, rel=0, abs=0)


def test_controller_table_codes_run_from_one_in_spec_order():
    """Code 0 is 'none'; the controllers follow with codes 1, 2, ... in spec order, each a spec function with a
    single joint-torque output; a task part names a function whose inputs the controller has."""
    table = API["controllers"]
    assert table[0] == {"code": 0, "name": "none", "function": None, "inputs": [], "task": None}
    assert [c["code"] for c in table] == list(range(len(table)))
    functions = {f["name"]: f for f in API["functions"]}
    spec_order = [f["name"] for f in API["functions"] if f["controller"]]
    assert [c["name"] for c in table[1:]] == spec_order
    for c in table[1:]:
        fn = functions[c["function"]]
        assert [o["name"] for o in fn["outputs"]] == ["tau"] and fn["outputs"][0]["shape"] == [API["dof"]]
        assert c["inputs"] == [a["name"] for a in fn["inputs"]]
        if c["task"]:
            task_inputs = {a["name"] for a in functions[c["task"]["function"]]["inputs"]}
            assert task_inputs | set(c["task"]["zero"]) <= set(c["inputs"]), c["name"]


def _controller_program() -> tuple[str, dict]:
    """C that declares one variable per controller input (from the manifest), fills them with seeded values,
    calls every controller through the X-macro argument lists and prints the torques, and prints the
    parameter layout the compiler gives next to the table's."""
    macro = ROBOT.upper()
    rng = np.random.default_rng(RNG_SEED)
    names = {}
    for c in API["controllers"][1:]:
        fn = next(f for f in API["functions"] if f["name"] == c["function"])
        for a in fn["inputs"]:
            names[a["name"]] = a["size"] if a["shape"] else 0
    values = {name: rng.uniform(0.05, 1.0, max(size, 1)) for name, size in names.items()}
    decls = []
    for name, size in names.items():
        if size:
            decls.append(
                f"static const {ROBOT}_real {name}[{size}] = {{{', '.join(repr(float(v)) for v in values[name])}}};"
            )
        else:
            decls.append(f"static const {ROBOT}_real {name} = {float(values[name][0])!r};")
    src = [
        f'#include "{ROBOT}.h"',
        f'#include "{ROBOT}_api.h"',
        "#include <stddef.h>",
        "#include <stdio.h>",
        *decls,
        "#define ARG(a) a,",
        f'#define LAYOUT_ARRAY(f, n, off) printf("param %s %d %d %d\\n", #f, n, off, '
        f"(int)(offsetof({ROBOT}_params, f) / sizeof({ROBOT}_real)));",
        f'#define LAYOUT_SCALAR(f, off) printf("param %s 1 %d %d\\n", #f, off, '
        f"(int)(offsetof({ROBOT}_params, f) / sizeof({ROBOT}_real)));",
        f"#define CALL(code, name, NAME) {{ {ROBOT}_real tau[{ROBOT.upper()}_DOF]; int i; "
        f'{ROBOT}_##name({macro}_CONTROLLER_ARGS_##name(ARG) &p, tau); printf("ctrl %d %s", code, #name); '
        f'for (i = 0; i < {macro}_DOF; ++i) printf(" %.17g", tau[i]); printf("\\n"); }}',
        '#define FN(name) printf("fn %s %d\\n", #name, ' + f"{ROBOT}_##name != NULL);",
        "int main(void) {",
        f"    {ROBOT}_params p;",
        f"    {ROBOT}_params_default(&p);",
        f"    {macro}_PARAM_ARRAYS(LAYOUT_ARRAY) {macro}_PARAM_SCALARS(LAYOUT_SCALAR)",
        f'    printf("count %d %d\\n", {macro}_PARAM_COUNT, {macro}_CONTROLLER_COUNT);',
        f"    {macro}_FUNCTIONS(FN) {macro}_SC_FUNCTIONS(FN)",
        f"    {macro}_CONTROLLERS(CALL)",
        "    return 0;",
        "}",
    ]
    return "\n".join(src) + "\n", values


@pytest.fixture(scope="module")
def controller_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("api")
    text, values = _controller_program()
    (tmp / "prog.c").write_text(text, encoding="utf-8")
    exe = tmp / "prog"
    flags = [f for f in h.STRICT if f != "-std=c99"] + ["-std=c11", "-Wno-address"]
    subprocess.run(
        ["gcc", *flags, f"-I{GEN / 'c'}", str(tmp / "prog.c"), str(GEN / "c" / f"{ROBOT}.c"), "-lm", "-o", str(exe)],
        check=True,
        capture_output=True,
        text=True,
    )
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines()
    return out, values


def test_xmacro_parameter_layout_is_the_structs(controller_run):
    """Each parameter field's offset in the table equals its offset in the C struct (offsetof), and the
    counts agree with the JSON; a shifted offset or a field in the wrong order fails."""
    out, _ = controller_run
    rows = [line.split()[1:] for line in out if line.startswith("param ")]
    assert [(name, int(n), int(off)) for name, n, off, _ in rows] == [
        (g["name"], g["count"], g["offset"]) for g in API["params"]
    ]
    assert all(int(off) == int(struct_off) for _, _, off, struct_off in rows)
    count = next(line for line in out if line.startswith("count ")).split()
    assert (int(count[1]), int(count[2])) == (API["param_count"], len(API["controllers"]))
    fns = [line.split()[1] for line in out if line.startswith("fn ")]
    assert fns == [f["name"] for f in API["functions"]] + [
        f["sincos"][len(ROBOT) + 1 :] for f in API["functions"] if f["sincos"]
    ]


def test_xmacro_controller_arguments_are_in_call_order(controller_run):
    """Every controller called from C through its X-macro argument list gives the numpy module's torque at
    the same inputs (1e-12): two same-typed arguments swapped in the table (K and D) change the torque."""
    out, values = controller_run
    numpy_module = import_generated(GEN / "python" / f"{ROBOT}.py")
    calls = [line.split() for line in out if line.startswith("ctrl ")]
    assert [int(c[1]) for c in calls] == [c["code"] for c in API["controllers"][1:]]
    for row, entry in zip(calls, API["controllers"][1:]):
        fn = next(f for f in API["functions"] if f["name"] == entry["function"])
        args = [
            values[a["name"]].reshape(a["shape"]) if a["shape"] else float(values[a["name"]][0]) for a in fn["inputs"]
        ]
        want = getattr(numpy_module, entry["function"])(*args)
        np.testing.assert_allclose([float(x) for x in row[3:]], want, rtol=1e-12, atol=1e-12, err_msg=entry["name"])
