"""A rigorous bound on the float rounding error of every generated output.

Why a bound and not a fixed tolerance: the outputs differ by orders of
magnitude in scale and in conditioning (sin of an angle sum near a zero,
2 x 2 Gram determinants near a singularity, gravity terms cancelling in the
complete law), so a single rtol/atol is either too loose to catch a real bug
or fails on honest rounding. Instead, for every output of every step, this
module evaluates the very bodies the C is printed from - derive.codegen's
lowering of the function the driver calls (cse.lower: chain rewrite, NaN
guards, robot parameters symbolic or folded, CSE temporaries in order; for
an `_sc` entry point, sincos_inputs.lower_sincos: the joint-trig form with
sin_q, cos_q as inputs) - and propagates, next to each exact value v, a
bound e with |float result - v| <= e, using only facts about IEEE single
precision (unit roundoff u = 2^-24). Each CSE temporary is one printed
value, bounded once and read by every entry that uses it:

- inputs are exact floats (firmware.record_inputs rounds them once): e = 0;
  a constant or robot parameter is rounded to float once: e = its exact
  rounding error;
- a k-term sum or product, evaluated in any order and grouping (so CSE and
  printer reordering are covered), adds gamma_{k-1} = (k-1)u / (1-(k-1)u)
  times the sum of |terms| (resp. |product|) (Higham, Accuracy and Stability
  of Numerical Algorithms, 2nd ed., sec. 3.1 and 3.4); the propagated input
  errors are bounded exactly: sum e_i, prod(|t_i| + e_i) - prod |t_i|;
- 1/y: (e_y / (|y| (|y| - e_y))), unbounded once e_y >= |y|; sqrt(x):
  e_x / (sqrt(x) + sqrt(x - e_x)) (both exact, not linearised); integer
  powers as the printer writes them, as products and one division;
- sinf/cosf: |cos x| e + e^2/2 for the argument error plus 1 ulp of the
  result (newlib's single-precision sin/cos are within 1 ulp); so the
  driver's sin_q, cos_q (sinf, cosf of the exact recorded q) enter an `_sc`
  body with 1 ulp each; sqrtf is correctly rounded (VSQRT.F32); fabsf is exact;
- each rounding also adds 2^-150, the absolute error of a subnormal result;
- a Piecewise whose condition is within its own error bound of flipping
  covers both branches (the target may take either).

The observer is a recurrence whose state errors contract (its error dynamics
have eigenvalues 1 - dt K_I); bounding it with absolute values step by step
would grow like (1 + dt |K_I|)^k and say nothing. Its state update is affine
in (sigma, tau_hat) with the exact matrix A_k = d(state')/d(state), so the
bound propagates each step's local rounding error r_j exactly through the
signed products: |error_k| <= sum_j |A_k ... A_(j+1)| r_j. This neglects only
u times the state error in the local rounding terms (relative 6e-8).

The host reference is double; its own error (2^-29 of these bounds) is
neglected. The comparison asserts |firmware - host| <= bound for every
entry; nothing here is tuned to the observed differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import cache

import numpy as np
import sympy as sp
from sympy.core.relational import Relational
from sympy.logic.boolalg import BooleanFunction

U = 2.0**-24
SUBNORMAL_ERROR = 2.0**-150


def gamma(k: int) -> float:
    return k * U / (1.0 - k * U)


@dataclass(frozen=True)
class Bounded:
    """Exact values v (evaluated in double) and bounds e on |float result - v|, per step."""

    v: np.ndarray
    e: np.ndarray


def float_rounding_error(value) -> float:
    """|fl32(x) - x| for a constant that the C holds as a float (literal or struct field)."""
    if isinstance(value, (float, sp.Float)):
        exact = Fraction(float(value))
    else:
        r = sp.Rational(value)
        exact = Fraction(int(r.p), int(r.q))
    as_float = Fraction(float(np.float32(float(exact))))
    err = abs(as_float - exact)
    return float(err) * (1.0 + 2.0**-50)  # round the bound itself up


class BoundEvaluator:
    """Evaluates SymPy trees on arrays of steps, carrying the rounding-error bound."""

    def __init__(self, leaves: dict[sp.Symbol, Bounded], steps: int):
        self.leaves = leaves
        self.steps = steps
        self.memo: dict[sp.Basic, Bounded] = {}
        self.conditions: dict[sp.Symbol, tuple[np.ndarray, np.ndarray]] = {}  # truth-valued temporaries
        self.ambiguous = np.zeros(steps, dtype=bool)  # a branch may differ on the target

    def bind(self, sym: sp.Symbol, expr) -> None:
        """A CSE temporary: evaluated once, then a leaf (a truth value for a condition)."""
        expr = sp.sympify(expr)
        if isinstance(expr, (Relational, BooleanFunction)):
            self.conditions[sym] = self._condition(expr)
        else:
            self.leaves[sym] = self(expr)

    def const(self, value) -> Bounded:
        v = float(value)
        return Bounded(np.full(self.steps, v), np.full(self.steps, float_rounding_error(value)))

    def __call__(self, expr) -> Bounded:
        expr = sp.sympify(expr)
        hit = self.memo.get(expr)
        if hit is None:
            with np.errstate(all="ignore"):
                hit = self._eval(expr)
            self.memo[expr] = hit
        return hit

    @staticmethod
    def _round(v: np.ndarray, prop: np.ndarray, ops: int, g: float | None = None) -> np.ndarray:
        """Propagated error plus the rounding of ops operations producing a result near v."""
        g = gamma(ops) if g is None else g
        return prop + g * (np.abs(v) + prop) + ops * SUBNORMAL_ERROR

    def _eval(self, x) -> Bounded:
        if x.is_Symbol:
            if x not in self.leaves:
                raise KeyError(f"no input value for symbol {x}")
            return self.leaves[x]
        if x.is_Number:
            return self.const(x)
        if x.is_Add:
            terms = [self(a) for a in x.args]
            v = np.sum([t.v for t in terms], axis=0)
            prop = np.sum([t.e for t in terms], axis=0)
            size = np.sum([np.abs(t.v) + t.e for t in terms], axis=0)
            k = len(terms) - 1
            return Bounded(v, prop + gamma(k) * size + k * SUBNORMAL_ERROR)
        if x.is_Mul:
            coeff, rest = x.as_coeff_Mul()
            factors = [self(a) for a in sp.Mul.make_args(rest)]
            sign = 1.0
            if coeff in (sp.S.One, sp.S.NegativeOne):
                sign = float(coeff)  # printed as a unary minus: exact
            else:
                factors.append(self.const(coeff))
            v = sign * np.prod([f.v for f in factors], axis=0)
            upper = np.prod([np.abs(f.v) + f.e for f in factors], axis=0)
            prop = upper - np.abs(v)
            k = len(factors) - 1
            return Bounded(v, prop + gamma(k) * upper + k * SUBNORMAL_ERROR)
        if x.is_Pow:
            return self._pow(x)
        if isinstance(x, sp.sin) or isinstance(x, sp.cos):
            a = self(x.args[0])
            v = np.sin(a.v) if isinstance(x, sp.sin) else np.cos(a.v)
            slope = np.abs(np.cos(a.v)) if isinstance(x, sp.sin) else np.abs(np.sin(a.v))
            prop = np.minimum(slope * a.e + a.e**2 / 2.0, 2.0)
            return Bounded(v, self._round(v, prop, 1, g=2.0 * U))  # 1 ulp <= 2u |result|
        if isinstance(x, sp.Abs):
            a = self(x.args[0])
            return Bounded(np.abs(a.v), a.e)
        if isinstance(x, sp.Piecewise):
            return self._piecewise(x)
        if type(x).__name__ == "zero_unless_nan":
            self(x.args[0])
            return Bounded(np.zeros(self.steps), np.zeros(self.steps))
        raise NotImplementedError(f"rounding bound: no rule for {type(x).__name__} in {str(x)[:80]}")

    def _reciprocal(self, y: Bounded) -> Bounded:
        v = 1.0 / y.v
        ay = np.abs(y.v)
        prop = np.where(y.e < ay, y.e / (ay * (ay - y.e)), np.inf)
        return Bounded(v, self._round(v, prop, 1))

    def _sqrt(self, x: Bounded) -> Bounded:
        if np.any(x.v < 0):
            raise ValueError("rounding bound: square root of a negative value")
        v = np.sqrt(x.v)
        prop = np.where(x.v > 0, x.e / (v + np.sqrt(np.maximum(x.v - x.e, 0.0))), np.sqrt(x.e))
        return Bounded(v, self._round(v, prop, 1))

    def _power(self, b: Bounded, k: int) -> Bounded:
        """b^k as the printer writes it: a product of k copies."""
        if k == 1:
            return b
        v = b.v**k
        upper = (np.abs(b.v) + b.e) ** k
        prop = upper - np.abs(v)
        return Bounded(v, prop + gamma(k - 1) * upper + (k - 1) * SUBNORMAL_ERROR)

    def _pow(self, x) -> Bounded:
        base, exp = self(x.base), x.exp
        if exp.is_Integer and int(exp) != 0:
            k = int(exp)
            p = self._power(base, abs(k))
            return p if k > 0 else self._reciprocal(p)
        if exp.is_Rational and exp.q == 2:
            k = (abs(int(exp.p)) - 1) // 2  # x^(k + 1/2) = x^k sqrt(x)
            root = self._sqrt(base)
            if k > 0:
                p = self._power(base, k)
                v = p.v * root.v
                upper = (np.abs(p.v) + p.e) * (np.abs(root.v) + root.e)
                root = Bounded(v, upper - np.abs(v) + gamma(1) * upper + SUBNORMAL_ERROR)
            return root if exp > 0 else self._reciprocal(root)
        raise NotImplementedError(f"rounding bound: power {exp} (printed as pow(); no bound for powf)")

    def _condition(self, cond) -> tuple[np.ndarray, np.ndarray]:
        """(truth per step, whether the float evaluation may decide otherwise)."""
        if cond == sp.true:
            return np.ones(self.steps, dtype=bool), np.zeros(self.steps, dtype=bool)
        if cond in self.conditions:
            return self.conditions[cond]
        if not isinstance(cond, Relational):
            raise NotImplementedError(f"rounding bound: condition {cond}")
        lhs, rhs = self(cond.lhs), self(cond.rhs)
        ops = {"<": np.less, "<=": np.less_equal, ">": np.greater, ">=": np.greater_equal}
        if cond.rel_op not in ops:
            raise NotImplementedError(f"rounding bound: relation {cond.rel_op}")
        truth = ops[cond.rel_op](lhs.v, rhs.v)
        # a - b is computed with one more rounding; the decision is safe beyond both bounds
        margin = lhs.e + rhs.e + U * (np.abs(lhs.v) + np.abs(rhs.v))
        return truth, np.abs(lhs.v - rhs.v) <= margin

    def _piecewise(self, x) -> Bounded:
        *pieces, (default_expr, default_cond) = x.args
        if default_cond != sp.true:
            raise NotImplementedError("rounding bound: Piecewise without a default branch")
        result = self(default_expr)
        for value_expr, cond in reversed(pieces):
            branch = self(value_expr)
            truth, unsure = self._condition(cond)
            v = np.where(truth, branch.v, result.v)
            e = np.where(truth, branch.e, result.e)
            other_v = np.where(truth, result.v, branch.v)
            other_e = np.where(truth, result.e, branch.e)
            e = np.where(unsure, np.maximum(e, np.abs(other_v - v) + other_e), e)
            self.ambiguous |= unsure
            result = Bounded(v, e)
        return result


# ------------------------------------------------------------------ the model side


@dataclass(frozen=True)
class RobotSource:
    """A robot as python -m derive read it: its file (a URDF: with the load_urdf arguments that chose the
    chain, derive's --base, --tip, --lock, --name, --gravity), and the functions the generated folder
    holds when it was generated with --functions (None: every function). Hashable: the caches below key
    on it as on a planar robot file's path, which stays the plain form of a whole planar module."""

    path: str
    base: str | None = None
    tip: str | None = None
    lock: tuple[str, ...] = ()
    name: str | None = None
    gravity: str | None = None
    functions: tuple[str, ...] | None = None

    def __str__(self) -> str:
        return self.path


def robot_of(path: str, urdf_args: dict | None = None, api: dict | None = None):
    """What module_spec re-derives for a generated folder: a planar robot file's path (as given), or a
    RobotSource for a URDF with its load_urdf arguments and the manifest's selection (api["selection"],
    written by python -m derive --functions)."""
    selection = (api or {}).get("selection")
    functions = tuple(selection["functions"]) if selection else None
    if not str(path).lower().endswith(".urdf"):
        return path if functions is None else RobotSource(str(path), functions=functions)
    args = dict(urdf_args or {})
    return RobotSource(str(path), **{**args, "lock": tuple(args.get("lock", ()))}, functions=functions)


@cache
def module_spec(robot_path):
    """The spec the generated C was printed from (derive.codegen): for a planar robot file's path, or for
    a RobotSource (a URDF chain, or a planar file generated with --functions, reduced the same way)."""
    from derive import load_robot
    from derive.codegen.generate import build_module

    if not isinstance(robot_path, RobotSource):
        return build_module(load_robot(robot_path))
    r = robot_path
    if r.path.lower().endswith(".urdf"):
        from derive.urdf import load_urdf

        robot = load_urdf(r.path, base=r.base, tip=r.tip, lock=r.lock, gravity=r.gravity, name=r.name)
    else:
        robot = load_robot(r.path)
    return build_module(robot, functions=r.functions)


@cache
def _shared_lowering(robot_path, folded: bool) -> dict:
    """A spatial module's one lowering per build (derive.codegen.shared_lowering, as generate.lower_all)."""
    from derive.codegen.shared_lowering import lower_shared

    return lower_shared(module_spec(robot_path), folded)


@cache
def lowered_body(robot_path, name: str, folded: bool):
    """(spec, lowered body) of the C function `name` as derive.codegen prints it: a spec
    function (cse.lower, the trig form it chooses; a spatial chain's slice of the shared lowering) or
    its `_sc` entry point (lower_sincos)."""
    from derive.codegen.cse import lower
    from derive.codegen.sincos_inputs import SUFFIX, lower_sincos, sincos_variant

    spec = module_spec(robot_path)
    fns = {fn.name: fn for fn in spec.functions}

    def plain(fn):
        return _shared_lowering(robot_path, folded)[fn.name] if spec.program else lower(fn, spec, fold=folded)

    if name not in fns and name.endswith(SUFFIX) and name[: -len(SUFFIX)] in fns:
        fn = fns[name[: -len(SUFFIX)]]
        variant = sincos_variant(spec, fn)
        return variant, lower_sincos(spec, fn, variant, folded, plain(fn))
    if name not in fns:
        raise KeyError(f"{robot_path}: no generated function {name!r}")
    return fns[name], plain(fns[name])


def exact_outputs(fn, param_values: dict) -> list[sp.Expr]:
    """fn's output entries as exact expressions of its inputs (parameters substituted)."""
    return [sp.sympify(v).xreplace(param_values) for out in fn.outputs for v in out.values]


def _state_free_definitions(fn, param_values: dict, state_syms, exprs: list[sp.Expr]):
    """For a function written in named intermediates (a spatial chain's program): (exprs with every
    intermediate that depends on the state inlined, the state-free intermediates in order). The latter
    are constants for d(state')/d(state), so both the step and its Jacobian can be evaluated through them
    (lambdify's cse) without expanding the whole program."""
    from derive.codegen.dag import symbols_in

    state = set(state_syms)
    dependent: dict[sp.Symbol, sp.Expr] = {}
    free = []
    for sym, expr in fn.definitions:
        expr = sp.sympify(expr).xreplace(param_values)
        if symbols_in([expr]) & (state | set(dependent)):
            dependent[sym] = expr.xreplace(dependent)
        else:
            free.append((sym, expr))
    return [x.xreplace(dependent) for x in exprs], free


def parameter_leaves(spec, steps: int) -> dict[sp.Symbol, Bounded]:
    """Robot parameters as the firmware holds them in its struct: each rounded to float once."""
    leaves = {}
    for f in spec.params:
        leaves[f.symbol] = Bounded(np.full(steps, float(f.value)), np.full(steps, float_rounding_error(f.value)))
    return leaves


def input_leaves(fn, arrays: dict[str, np.ndarray], steps: int) -> dict[sp.Symbol, Bounded]:
    """Exact float inputs (e = 0), by argument name; sin_q, cos_q of an `_sc` entry point are
    the float sinf, cosf of q: within 1 ulp of the exact sine and cosine."""
    leaves = {}
    for arg in fn.inputs:
        if arg.in_state or arg.name in ("sin_q", "cos_q"):
            continue
        data = np.asarray(arrays[arg.name], dtype=np.float64).reshape(steps, -1)
        for i, sym in enumerate(arg.values):
            leaves[sym] = Bounded(data[:, i], np.zeros(steps))
    names = {a.name: a for a in fn.inputs}
    if "sin_q" in names:
        trig = BoundEvaluator(leaves, steps)
        for s_sym, c_sym, q_sym in zip(names["sin_q"].values, names["cos_q"].values, names["q"].values):
            leaves[s_sym] = trig(sp.sin(q_sym))
            leaves[c_sym] = trig(sp.cos(q_sym))
    return leaves


def evaluate_body(lowered, leaves: dict[sp.Symbol, Bounded], steps: int) -> tuple[list[Bounded], np.ndarray]:
    """Every output entry of a lowered body (flattened, in output order) and the ambiguity flags:
    the temporaries in their printed order, each bounded once, then the outputs."""
    ev = BoundEvaluator(dict(leaves), steps)
    for sym, expr in lowered.temps:
        ev.bind(sym, expr)
    return [ev(x) for out in lowered.outputs for x in out], ev.ambiguous


# ------------------------------------------------------- the driver's outputs


@dataclass(frozen=True)
class LabelBound:
    """Exact values and error bounds of one output label: (steps, width) each."""

    steps: np.ndarray
    values: np.ndarray
    bounds: np.ndarray
    ambiguous: np.ndarray  # (steps,) a Piecewise branch may differ on the target


def _stack(entries: list[Bounded]) -> tuple[np.ndarray, np.ndarray]:
    return np.stack([b.v for b in entries], axis=1), np.stack([b.e for b in entries], axis=1)


def bound_call(
    robot_path: str | RobotSource,
    name: str,
    folded: bool,
    arrays: dict[str, np.ndarray],
    steps: int,
    extra: dict[sp.Symbol, Bounded] | None = None,
) -> tuple[list[Bounded], np.ndarray]:
    """The bounded outputs of one C function on the given inputs."""
    spec = module_spec(robot_path)
    fn, lowered = lowered_body(robot_path, name, folded)
    leaves = {**input_leaves(fn, arrays, steps), **({} if folded else parameter_leaves(spec, steps)), **(extra or {})}
    return evaluate_body(lowered, leaves, steps)


def bound_driver_outputs(recording, robot_path: str | RobotSource, folded: bool) -> dict[str, LabelBound]:
    """Exact value and rounding-error bound of every output firmware/main.c prints: each call of
    recording.calls, the controller step's torque (its `_sc` body) and the observer states."""
    steps = recording.steps
    all_steps = np.arange(steps)
    result: dict[str, LabelBound] = {}
    for label in recording.calls:
        entries, unsure = bound_call(robot_path, label, folded, recording.arrays, steps)
        result[label] = LabelBound(all_steps, *_stack(entries), unsure)
    entries, unsure = bound_call(robot_path, recording.controller + "_sc", folded, recording.arrays, steps)
    result["control_step"] = LabelBound(all_steps, *_stack(entries), unsure)
    result.update(_observer_bounds(robot_path, recording, folded, result["control_step"]))
    return result


def _observer_bounds(robot_path, recording, folded, tau: LabelBound) -> dict[str, LabelBound]:
    spec = module_spec(robot_path)
    fns = {fn.name: fn for fn in spec.functions}
    steps = recording.steps
    # the observer: the stateful functions without (init) and with (step) the state as an input
    init_fn = next(f for f in spec.functions if f.uses_state and not any(a.in_state for a in f.inputs))
    step_fn = next(f for f in spec.functions if f.uses_state and any(a.in_state for a in f.inputs))
    state_args = [a for a in step_fn.inputs if a.in_state]
    width = sum(a.size for a in state_args)
    out: dict[str, LabelBound] = {}

    def split(prefix, label_steps, values, bounds, unsure):
        offset = 0
        for a in state_args:
            out[f"{prefix}{a.name}"] = LabelBound(
                label_steps, values[:, offset : offset + a.size], bounds[:, offset : offset + a.size], unsure
            )
            offset += a.size

    # observer_init at step 0 (the plain entry point: main.c calls it once)
    first = {name: value[:1] for name, value in recording.arrays.items()}
    entries, _ = bound_call(robot_path, init_fn.name, folded, first, 1)
    init_v, init_e = _stack(entries)
    if [a.name for a in init_fn.outputs] != [a.name for a in state_args]:
        raise ValueError(
            f"{init_fn.name} writes {[a.name for a in init_fn.outputs]}, the step reads {[a.name for a in state_args]}"
        )
    split("observer_init_", np.array([0]), init_v, init_e, np.zeros(1, bool))

    # 1. the exact state chain, sequentially, in double (the spec's exact outputs)
    state_syms = [s for a in state_args for s in a.values]
    other = [a for a in step_fn.inputs if not a.in_state]
    exprs = exact_outputs(step_fn, spec.param_values)
    in_syms = [s for a in other for s in a.values]
    if step_fn.definitions:  # a spatial chain's step reads the program's intermediates
        exprs, free = _state_free_definitions(step_fn, spec.param_values, state_syms, exprs)
        through = lambda ex: (free, ex)  # noqa: E731 - lambdify's cse: the intermediates as assignments
        step_exact = sp.lambdify(in_syms + state_syms, exprs, "numpy", cse=through)
        jacobian = sp.Matrix(exprs).jacobian(state_syms)
        jac_fn = sp.lambdify(in_syms, list(jacobian), "numpy", cse=through)
        rows, cols = jacobian.shape
        reshape = lambda a: np.array(a, dtype=np.float64).reshape(rows, cols)  # noqa: E731
    else:
        step_exact = sp.lambdify(in_syms + state_syms, exprs, "numpy")
        # A = d(state')/d(state): constant coefficients of an affine update
        jac_fn = sp.lambdify(in_syms, sp.Matrix(exprs).jacobian(state_syms), "numpy")
        reshape = lambda a: np.array(a, dtype=np.float64)  # noqa: E731
    (torque_out,) = fns[recording.controller].outputs
    torque = torque_out.name  # the observer's input fed with the commanded torque

    def inputs_at(k):
        row = []
        for a in other:
            data = tau.values[k] if a.name == torque else recording.arrays[a.name][k].astype(np.float64)
            row.extend(np.atleast_1d(data).tolist())
        return row

    state = init_v[0].copy()
    states_before = np.empty((steps, width))
    states_after = np.empty((steps, width))
    amplification = np.empty((steps, width, width))
    for k in range(steps):
        args = inputs_at(k)
        states_before[k] = state
        state = np.array(step_exact(*args, *state), dtype=np.float64)
        states_after[k] = state
        amplification[k] = reshape(jac_fn(*args))

    # 2. local rounding error of every step at once, on the _sc body the step runs
    #    (state exact, the commanded torque carries its bound)
    tau_arg = next(a for a in other if a.name == torque)
    extra = {sym: Bounded(tau.values[:, i], tau.bounds[:, i]) for i, sym in enumerate(tau_arg.values)}
    extra.update({sym: Bounded(states_before[:, i], np.zeros(steps)) for i, sym in enumerate(state_syms)})
    arrays = {**recording.arrays, torque: tau.values}
    entries, unsure = bound_call(robot_path, step_fn.name + "_sc", folded, arrays, steps, extra)
    values, local = _stack(entries)
    if not np.allclose(values, states_after, rtol=1e-12, atol=1e-12):
        worst = float(np.max(np.abs(values - states_after)))
        raise AssertionError(f"observer chain: the _sc body and the exact step disagree by {worst:g}")

    # 3. propagate through the signed products of A (contracting), then take |.|
    injected = [init_e[0]]
    products = [np.eye(width)]
    bounds = np.empty((steps, width))
    for k in range(steps):
        products = [amplification[k] @ p for p in products]
        products.append(np.eye(width))
        injected.append(local[k])
        bounds[k] = sum(np.abs(p) @ c for p, c in zip(products, injected))
    unsure_state = np.logical_or.accumulate(unsure | tau.ambiguous)
    split("observer_", np.arange(steps), states_after, bounds, unsure_state)
    return out
