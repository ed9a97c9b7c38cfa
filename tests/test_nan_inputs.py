"""A NaN in one input is NaN in exactly the outputs that input reaches, in every target.

"Reaches" (docs/c_api.md): the input's symbol is a free symbol of the output's
expression in the derivation, counting every branch and condition of a
Piecewise. The expected pattern is computed here from the SymPy spec alone (a
walk over the expression DAG), never from another generated variant, so a
guard dropped in the lowering (derive/codegen/nan_guard.py) shows in every
target at once: the avoidance torque's inactive branch would return 0 for a
NaN k_s, eps or m_threshold.

For every generated function, every input entry and every robot parameter:
that one entry NaN, the others seeded valid values, at configurations where
each Piecewise picks each branch (asserted below, with an mpmath evaluation of
the conditions); plus the clean state, which must be finite everywhere.
Targets: the numpy module, the C bindings on generated/python/libarm3.so (as `make
bindings` built it), the saved CasADi functions, the bindings on a float build
of the same recipe, folded double and float builds (strict portable flags),
and the C-only _sc entry points (double, float, folded), whose sin_q[i] and
cos_q[i] stand for sin q_i and cos q_i: an angle sum's sin or cos reads the
sin and cos of every joint in it, a joint's own sin only sin_q[i].
"""

from __future__ import annotations

from pathlib import Path

import codegen_helpers as h
import mpmath
import numpy as np
import pytest
import sympy as sp

from armgen.modules import import_generated
from derive.codegen.sincos_inputs import sincos_functions

GENERATED = h.GENERATED
LIBRARY = h.GENERATED / "python" / "libarm3.so"
MODULE = h.module_spec(h.ARM3)
FUNCTIONS = {fn.name: fn for fn in MODULE.functions}
SC_VARIANTS = {variant.name: (fn, variant) for fn, variant in sincos_functions(MODULE)}
SEED = 20240610
CONFIGS_PER_BRANCH = 2
# m_threshold (m^2) that keeps the avoidance inactive (below every sampled m) or active (above every m).
THRESHOLD = {"inactive": 1e-4, "active": 1.0}
# |sin q2|, |sin q3| >= sin(0.3): m stays well above the inactive threshold.
JOINT_RANGE = (0.3, np.pi - 0.3)

TARGETS = ("numpy", "bindings", "casadi", "bindings_float", "c_double_folded", "c_float_folded")
SC_TARGETS = ("sc_double", "sc_float", "sc_double_folded")


# ------------------------------------------------- the expected pattern, from the spec


class Reads:
    """Per expression node, the input symbols it reads: its free symbols,
    through every Piecewise branch and condition. With joint_trig, the reads
    of an _sc entry point: sin(q_i) reads ("sin", q_i), cos(q_i) ("cos", q_i),
    the sin or cos of any other function of the joints reads both for each
    joint in it (angle addition), and a joint elsewhere reads q_i itself."""

    def __init__(self, joints=(), joint_trig=False):
        self.joints = set(joints)
        self.joint_trig = joint_trig
        self.memo: dict = {}

    def __call__(self, expr) -> frozenset:
        stack = [sp.sympify(expr)]
        while stack:
            node = stack[-1]
            if node in self.memo:
                stack.pop()
                continue
            if self.joint_trig and isinstance(node, (sp.sin, sp.cos)) and node.args[0].free_symbols <= self.joints:
                angle = node.args[0]
                if angle in self.joints:
                    self.memo[node] = frozenset({("sin" if isinstance(node, sp.sin) else "cos", angle)})
                else:
                    self.memo[node] = frozenset((k, q) for q in angle.free_symbols for k in ("sin", "cos"))
                stack.pop()
                continue
            pending = [a for a in node.args if a not in self.memo]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            own = {node} if node.is_Symbol else set()
            self.memo[node] = frozenset(own.union(*(self.memo[a] for a in node.args)))
        return self.memo[sp.sympify(expr)]


def entries(fn, with_params: bool, variant=None):
    """(label, what it reads) of every input entry of fn (or of its _sc variant) and parameter."""
    out = []
    q = fn.input("q").values if variant is not None else ()
    for arg in (variant or fn).inputs:
        for j, sym in enumerate(arg.values):
            if arg.name in ("sin_q", "cos_q"):
                out.append((f"{arg.name}[{j}]", (arg.name[:3], q[j])))
            else:
                out.append((arg.name if arg.is_scalar else f"{arg.name}[{j}]", sym))
    if with_params:
        out.extend((f"params {p.symbol}", p.symbol) for p in MODULE.params)
    return out


def expected_reads(fn, variant=None) -> list[list[frozenset]]:
    """Per output, per entry: what that output entry reads."""
    reads = Reads(fn.input("q").values, joint_trig=True) if variant is not None else Reads()
    return [[reads(x) for x in arg.values] for arg in fn.outputs]


def piecewise_conditions(fn) -> list:
    """The conditions of every Piecewise in fn's outputs (all but the default branch)."""
    seen, found, stack = set(), [], [sp.sympify(x) for arg in fn.outputs for x in arg.values]
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if isinstance(node, sp.Piecewise):
            found.extend(cond for _, cond in node.args[:-1] if cond not in found)
        stack.extend(node.args)
    return found


# ----------------------------------------------------------------- the states


def configurations(fn) -> list[tuple[str, dict]]:
    """(branch, {input: value}) valid configurations; with m_threshold both branches."""
    rng = np.random.default_rng(SEED + h.seed_of(fn.name))
    branches = list(THRESHOLD) if any(a.name == "m_threshold" for a in fn.inputs) else ["-"]
    out = []
    for branch in branches:
        for index in range(CONFIGS_PER_BRANCH):
            values = {}
            for arg in fn.inputs:
                lo, hi = h.RANGES[arg.name]
                values[arg.name] = rng.uniform(lo, hi, arg.shape)
            if "q" in values:
                q = values["q"]
                q[1:] = rng.choice([-1.0, 1.0], MODULE.n - 1) * rng.uniform(*JOINT_RANGE, MODULE.n - 1)
            if "dq" in values:  # every joint rate positive in one configuration, negative in the next (sign(dq))
                values["dq"] = np.abs(values["dq"]) * np.where((np.arange(MODULE.n) + index) % 2 == 0, 1.0, -1.0)
            if "k_s" in values:
                values["k_s"] = np.array(rng.uniform(0.5, 2.0))
            if branch in THRESHOLD:
                values["m_threshold"] = np.array(THRESHOLD[branch])
            out.append((branch, {k: np.asarray(v, dtype=np.float64) for k, v in values.items()}))
    return out


class Cases:
    """Every state of one function: per configuration, the clean state and one
    state per entry with that entry NaN (as float32 values, exact in float builds).
    For an _sc variant, sin_q and cos_q are libm's of the clean q."""

    def __init__(self, fn, with_params: bool, variant=None):
        self.fn, self.variant = fn, variant
        self.entries = entries(fn, with_params, variant)
        params = h.perturbed_params(MODULE, h.PARAM_SEED)
        names = [a.name for a in (variant or fn).inputs]
        self.labels, self.poisoned, rows, self.params = [], [], [], []
        for branch, values in configurations(fn):
            values = {k: np.asarray(v, dtype=np.float32).astype(np.float64) for k, v in values.items()}
            if variant is not None:
                values["sin_q"], values["cos_q"] = np.sin(values["q"]), np.cos(values["q"])
            for k in [None] + list(range(len(self.entries))):
                state = {name: values[name].copy() for name in names}
                pstate = dict(params)
                if k is not None:
                    self._poison(state, pstate, *self.entries[k])
                self.labels.append((branch, "none" if k is None else self.entries[k][0]))
                self.poisoned.append(None if k is None else self.entries[k][1])
                rows.append(state)
                self.params.append(pstate)
        self.inputs = {name: np.array([r[name] for r in rows], dtype=np.float64) for name in names}
        self.count = len(rows)

    def _poison(self, state, pstate, label, what):
        if label.startswith("params "):
            pstate[what] = np.nan
        elif isinstance(what, tuple):  # ("sin" | "cos", q_j)
            state[f"{what[0]}_q"][list(self.fn.input("q").values).index(what[1])] = np.nan
        else:
            for arg in self.fn.inputs:
                if what in arg.values:
                    flat = np.array(state[arg.name], dtype=np.float64).reshape(-1)
                    flat[list(arg.values).index(what)] = np.nan
                    state[arg.name] = flat.reshape(arg.shape)

    def params_arrays(self) -> dict:
        """{group: array (count, n) or (count,)} of the per-state parameters."""
        groups: dict = {}
        for f in MODULE.params:
            column = np.array([p[f.symbol] for p in self.params])
            if f.index is None:
                groups[f.group] = column
            else:
                groups.setdefault(f.group, []).append(column)
        return {g: (np.stack(v, axis=1) if isinstance(v, list) else v) for g, v in groups.items()}


# ----------------------------------------------------------------- the targets


class Targets:
    """Loaded targets; a short repr (a failure's traceback prints fixtures)."""

    def __init__(self, build_dir: Path):
        robot = MODULE.robot
        if not LIBRARY.exists():
            pytest.fail(f"{LIBRARY} missing: build it with `make bindings`")
        stale = [p.name for p in (GENERATED / "c").glob("*.[ch]") if p.stat().st_mtime > LIBRARY.stat().st_mtime]
        if stale:
            pytest.fail(f"{LIBRARY} is older than generated/c ({', '.join(stale)}): run `make bindings`")
        self.numpy = import_generated(GENERATED / "python" / f"{robot}.py", "_nan_numpy")
        bindings = import_generated(GENERATED / "python" / f"{robot}_c.py", "_nan_bindings")
        self.bindings = bindings.load(LIBRARY)
        float_library = h.make_bindings_library(GENERATED / "c", h.ARM3, "float")
        self.bindings_float = bindings.load(float_library, "float")
        c_dir = GENERATED / "c"
        builds = {"c_double_folded": ("double", True), "c_float_folded": ("float", True)}
        jobs, libs = [], {}
        for name, (real, fold) in builds.items():
            libs[name] = build_dir / f"lib{robot}_{name}.so"
            jobs.append(h.shared_library_job([c_dir / f"{robot}.c"], libs[name], robot, real, fold))
        build_dir.mkdir(parents=True, exist_ok=True)
        h.compile_all(jobs)
        self.c = {name: h.load_build(MODULE, c_dir, libs[name], *builds[name]) for name in builds}
        self.c["sc_double"] = h.load_build(MODULE, c_dir, LIBRARY, "double", False)
        self.c["sc_float"] = h.load_build(MODULE, c_dir, float_library, "float", False)
        self.c["sc_double_folded"] = self.c["c_double_folded"]

    def __repr__(self) -> str:
        return "Targets()"

    def evaluate(self, target: str, cases: Cases) -> list[np.ndarray]:
        fn = cases.variant or cases.fn
        args = [cases.inputs[a.name] for a in fn.inputs]
        if target in ("numpy", "bindings", "bindings_float"):
            mod = getattr(self, target)
            out = getattr(mod, fn.name)(*args, params=self.numpy.Params(**cases.params_arrays()))
            return list(out) if isinstance(out, tuple) else [out]
        if target == "casadi":
            return self._casadi(fn, args, cases)
        build = self.c[target]
        if build.fold:
            return build.call(fn, cases.inputs, None)
        rows = [
            build.call(fn, {k: v[i : i + 1] for k, v in cases.inputs.items()}, cases.params[i])
            for i in range(cases.count)
        ]
        return [np.concatenate([r[k] for r in rows]) for k in range(len(fn.outputs))]

    def _casadi(self, fn, args, cases: Cases) -> list[np.ndarray]:
        import casadi

        f = casadi.Function.load(str(GENERATED / "casadi" / "arm3" / f"{fn.name}.casadi"))
        count = cases.count
        cols = [
            np.concatenate(list(a), axis=1) if len(arg.shape) == 2 else a.reshape(count, -1).T
            for arg, a in zip(fn.inputs, args)
        ]
        pmat = np.array([[p[f_.symbol] for f_ in MODULE.params] for p in cases.params]).T
        res = f.map(count)(*cols, pmat)
        res = res if isinstance(res, (list, tuple)) else [res]
        outs = []
        for arg, r in zip(fn.outputs, res):
            r = np.array(r)
            if len(arg.shape) == 2:
                c = arg.shape[1]
                outs.append(np.stack([r[:, k * c : (k + 1) * c] for k in range(count)]))
            else:
                outs.append(r.T.reshape((count, *arg.shape)))
        return outs


@pytest.fixture(scope="module")
def targets(tmp_path_factory):
    return Targets(tmp_path_factory.mktemp("nan_builds"))


def assert_nan_pattern(target: str, cases: Cases, got: list) -> None:
    """NaN exactly where the poisoned entry is read; finite everywhere else."""
    fn = cases.fn
    reads = expected_reads(fn, cases.variant)
    for arg, g, arg_reads in zip(fn.outputs, got, reads):
        flat = np.asarray(g, dtype=np.float64).reshape(cases.count, -1)
        for i, poisoned in enumerate(cases.poisoned):
            for j, read in enumerate(arg_reads):
                expect_nan = poisoned is not None and poisoned in read
                value = flat[i, j]
                if expect_nan != bool(np.isnan(value)) or (not expect_nan and not np.isfinite(value)):
                    branch, label = cases.labels[i]
                    raise AssertionError(
                        f"{target}: {(cases.variant or fn).name}: NaN in {label} (configuration: avoidance {branch}) "
                        f"gave {arg.name}[{j}] ({arg.labels[j]}) = {value!r}; expected "
                        f"{'NaN: the entry is a free symbol of it' if expect_nan else 'a finite value: it does not read the entry'}"
                    )


@pytest.mark.parametrize("name", list(FUNCTIONS))
@pytest.mark.parametrize("target", TARGETS)
def test_nan_in_one_input_is_nan_exactly_in_the_outputs_it_reaches(targets, target, name):
    fn = FUNCTIONS[name]
    cases = Cases(fn, with_params=not target.endswith("_folded"))
    assert_nan_pattern(target, cases, targets.evaluate(target, cases))


@pytest.mark.parametrize("name", list(SC_VARIANTS))
@pytest.mark.parametrize("target", SC_TARGETS)
def test_sc_entry_point_nan_in_one_input_is_nan_exactly_in_the_outputs_it_reaches(targets, target, name):
    fn, variant = SC_VARIANTS[name]
    cases = Cases(fn, with_params=not target.endswith("_folded"), variant=variant)
    assert_nan_pattern(target, cases, targets.evaluate(target, cases))


PIECEWISE = [name for name, fn in FUNCTIONS.items() if piecewise_conditions(fn)]


@pytest.mark.parametrize("name", PIECEWISE)
def test_configurations_select_each_branch_of_every_piecewise(name):
    """The states above exercise both branches: at every Piecewise condition some
    configuration makes it true and some false (30-digit evaluation of the spec's
    condition), else a guard on one branch would go unchecked."""
    fn = FUNCTIONS[name]
    params = h.perturbed_params(MODULE, h.PARAM_SEED)
    conditions = piecewise_conditions(fn)
    assert conditions
    outcomes = {cond: set() for cond in conditions}
    with mpmath.workdps(h.ORACLE_DIGITS):
        for _, values in configurations(fn):
            env = {s: mpmath.mpf(float(v)) for s, v in params.items()}
            for arg in fn.inputs:
                for sym, x in zip(arg.values, np.ravel(np.float32(values[arg.name]))):
                    env[sym] = mpmath.mpf(float(x))
            ev = h.DagEvaluator(env)
            for cond in conditions:
                outcomes[cond].add(bool(ev(cond)[0]))
    for cond, seen in outcomes.items():
        assert seen == {True, False}, f"{name}: condition {cond} only ever {seen}"


def test_expected_pattern_reads_every_argument_but_the_invariant_angles():
    """The oracle is not vacuous: every argument entry of every function is read
    by one of its outputs, except q1 where the function does not depend on the
    base angle (M, C, m, ... see the rotation invariance of a planar arm) and q3
    in the report's two-link measure l1 l2 |sin q2|; and the avoidance gains
    k_s, eps, m_threshold are read through the Piecewise (the branch that a
    dropped guard would hide)."""
    for fn in FUNCTIONS.values():
        reads = set().union(*(r for out in expected_reads(fn) for r in out))
        unread = {label for label, what in entries(fn, with_params=False) if what not in reads}
        allowed = {"q[0]", "q[2]"} if fn.name.endswith("_report") else {"q[0]"}
        if fn.name == "base_parameters":  # the parameters no base parameter contains (m1: never identifiable)
            k = MODULE.identification.base.k
            allowed = {f"theta[{j}]" for j in range(k.cols) if all(k[b, j] == 0 for b in range(k.rows))}
        assert unread <= allowed, f"{fn.name}: {sorted(unread)} read by no output"
    avoid = FUNCTIONS["singularity_avoidance"]
    tau_reads = expected_reads(avoid)[0]
    for name in ("k_s", "eps", "m_threshold"):
        assert all(avoid.input(name).values[0] in r for r in tau_reads[1:]), name
