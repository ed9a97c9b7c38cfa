"""The numpy module and the C bindings accept and refuse the same arguments.

For every function and every argument, and every field of params: wrong core
shapes, text (also numeric text), None, bool, complex and ragged sequences
raise ValueError in both, with the same message naming the function, the
argument, what it must be and what it got; the accepted forms (numbers of
the core shape, with batch dimensions, ints, Fractions; params per state,
shape (B, n), or broadcast) give the same values in both, and per-state
parameters give, state by state, what a call with that state's parameters
gives (docs/c_api.md, "Python arguments").
"""

from __future__ import annotations

import re
from fractions import Fraction

import codegen_helpers as h
import numpy as np
import pytest

from armgen.modules import import_generated

MODULE = h.module_spec(h.ARM3)
N = MODULE.n
FUNCTIONS = {fn.name: fn for fn in MODULE.functions}
RTOL = 1e-10  # numpy and C evaluate the same expressions; sin/cos and rounding order may differ
SEED = 77


@pytest.fixture(scope="module")
def modules():
    library = h.GENERATED / "python" / "libarm3.so"  # where the bindings look (beside themselves)
    if not library.exists():
        pytest.fail(f"{library} missing: build it with `make bindings`")
    numpy_module = import_generated(h.GENERATED / "python" / "arm3.py", "_parity_numpy")
    bindings = import_generated(h.GENERATED / "python" / "arm3_c.py", "_parity_bindings")
    return Modules(numpy_module, bindings)


class Modules:
    def __init__(self, numpy_module, bindings):
        self.numpy, self.bindings = numpy_module, bindings

    def __repr__(self) -> str:
        return "Modules(numpy, bindings)"

    def both(self):
        return (("numpy", self.numpy), ("bindings", self.bindings))


def valid_args(fn, rng, batch=()) -> dict:
    out = {}
    for arg in fn.inputs:
        lo, hi = h.RANGES[arg.name]
        out[arg.name] = rng.uniform(lo, hi, batch + arg.shape)
    return out


def outcome(mod, fn, args: dict, params=None):
    """("ok", outputs) or ("error", type name, message) of one call."""
    try:
        out = getattr(mod, fn.name)(*(args[a.name] for a in fn.inputs), params=params)
    except Exception as exc:  # noqa: BLE001 - the type is what is compared
        return ("error", type(exc).__name__, str(exc))
    return ("ok", [np.asarray(o, dtype=np.float64) for o in (out if isinstance(out, tuple) else (out,))])


def assert_same_refusal(modules, fn, args, params, argument: str, got_text: str | None = None):
    """Both modules raise ValueError with one message naming fn, the argument and what it got."""
    results = {name: outcome(mod, fn, args, params) for name, mod in modules.both()}
    for name, res in results.items():
        assert res[0] == "error" and res[1] == "ValueError", (
            f"{name}: {fn.name}({argument} bad) should raise ValueError, got {res[:2]} {res[2] if res[0] == 'error' else ''}"
        )
    message = results["numpy"][2]
    assert results["bindings"][2] == message, (
        f"{fn.name}: messages differ:\n  numpy:    {message}\n  bindings: {results['bindings'][2]}"
    )
    assert message.startswith(f"{fn.name}: {argument} must "), message
    if got_text is not None:
        assert f"got {got_text}" in message, message
    return message


def bad_shapes(shape: tuple) -> list[tuple]:
    """Core shapes near the right one: one entry more or less per dimension, transposed."""
    if not shape:
        return []
    out = []
    for d in range(len(shape)):
        for delta in (1, -1):
            s = list(shape)
            s[d] += delta
            out.append(tuple(s))
    if len(shape) == 2:
        out.append((shape[1], shape[0]) if shape[0] != shape[1] else (shape[0] * shape[1],))
    return [s for s in out if s != shape and all(k > 0 for k in s)]


def bad_values(shape: tuple) -> list[tuple[str, object, str]]:
    """(what, value, start of the 'got' text) of values that are not real numbers a double holds."""
    full = lambda x: np.full(shape, x, dtype=object).tolist() if shape else x  # noqa: E731
    ragged = [[0.1, 0.2], [0.3]] if shape else [[0.1], []]
    return [
        ("text", full("abc"), "str 'abc'"),
        ("numeric text", full("0.5"), "str '0.5'"),
        ("None", full(None), "NoneType None"),
        ("bool", full(True), "bool True"),
        ("complex", full(1 + 2j), "complex (1+2j)"),
        ("ragged", ragged, None),
        ("an int beyond the double range", full(10**400), "int 1000000000"),
    ]


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_every_argument_with_a_wrong_shape_or_non_numbers_is_refused_alike(modules, name):
    fn = FUNCTIONS[name]
    rng = np.random.default_rng(SEED + h.seed_of(name))
    checked = 0
    for arg in fn.inputs:
        for shape in bad_shapes(arg.shape):
            args = valid_args(fn, rng)
            args[arg.name] = rng.uniform(-1, 1, shape)
            message = assert_same_refusal(modules, fn, args, None, arg.name, str(shape))
            assert str(arg.shape) in message, message
            checked += 1
        for what, value, got in bad_values(arg.shape):
            if what == "ragged" and not arg.shape:
                continue
            args = valid_args(fn, rng)
            args[arg.name] = value
            assert_same_refusal(modules, fn, args, None, arg.name, got)
            checked += 1
    assert checked >= 5 * len(fn.inputs)


PARAM_FIELDS = ("length", "mass", "com", "inertia", "gravity")


@pytest.mark.parametrize("field", PARAM_FIELDS)
def test_every_params_field_with_a_wrong_shape_or_non_numbers_is_refused_alike(modules, field):
    """Also for functions that do not use the field (joint_pd_uncompensated uses none):
    a Params is checked whole, so the same object is refused everywhere."""
    rng = np.random.default_rng(SEED)
    default = modules.numpy.DEFAULT_PARAMS
    for fn in (FUNCTIONS["gravity_torque"], FUNCTIONS["complete_control"], FUNCTIONS["joint_pd_uncompensated"]):
        args = valid_args(fn, rng)
        core = () if field == "gravity" else (N,)
        for shape in bad_shapes(core):
            params = default._replace(**{field: tuple(rng.uniform(0.1, 1.0, shape))})
            message = assert_same_refusal(modules, fn, args, params, f"params.{field}", str(shape))
            assert f"{core}" in message, message
        for what, value, got in bad_values(core):
            if what == "ragged" and not core:
                continue
            params = default._replace(**{field: value})
            assert_same_refusal(modules, fn, args, params, f"params.{field}", got)


def test_params_that_are_not_a_params_are_refused_alike(modules):
    fn = FUNCTIONS["mass_matrix"]
    args = valid_args(fn, np.random.default_rng(SEED))
    default = modules.numpy.DEFAULT_PARAMS
    for value in (tuple(default), default._asdict(), 9.81, "default"):
        message = assert_same_refusal(modules, fn, args, value, "params")
        assert type(value).__name__ in message and "length, mass, com, inertia, gravity" in message, message


def test_batch_dimensions_that_do_not_broadcast_are_refused_alike(modules):
    rng = np.random.default_rng(SEED)
    fn = FUNCTIONS["gravity_torque"]
    params = modules.numpy.DEFAULT_PARAMS._replace(mass=rng.uniform(1, 5, (4, N)))
    results = {name: outcome(mod, fn, {"q": rng.uniform(-1, 1, (5, N))}, params) for name, mod in modules.both()}
    assert results["numpy"] == results["bindings"], results
    assert results["numpy"][:2] == ("error", "ValueError")
    assert results["numpy"][2] == "gravity_torque: the batch dimensions do not broadcast: q (5,), params.mass (4,)"
    fn = FUNCTIONS["joint_pd"]
    args = valid_args(fn, rng)
    args["q"], args["K_p"] = rng.uniform(-1, 1, (2, N)), rng.uniform(-1, 1, (3, N, N))
    results = {name: outcome(mod, fn, args) for name, mod in modules.both()}
    assert results["numpy"] == results["bindings"] and results["numpy"][1] == "ValueError", results


def assert_close(a: list, b: list, what: str) -> None:
    assert len(a) == len(b), what
    for x, y in zip(a, b):
        assert x.shape == y.shape, f"{what}: shapes {x.shape} vs {y.shape}"
        scale = max(float(np.max(np.abs(y), initial=0.0)), 1.0)
        assert np.allclose(x, y, rtol=0, atol=RTOL * scale), f"{what}: max difference {np.max(np.abs(x - y)):.3g}"


def per_state_params(modules, rng, batch: int):
    default = modules.numpy.DEFAULT_PARAMS
    scale = lambda v: np.asarray(v) * rng.uniform(0.5, 1.5, (batch,) + np.shape(v))  # noqa: E731
    return default._replace(
        length=scale(default.length),
        mass=scale(default.mass),
        com=scale(default.com),
        inertia=scale(default.inertia),
        gravity=scale(default.gravity),
    )


def row(params, i: int):
    return type(params)(*(np.asarray(v)[i] for v in params))


@pytest.mark.parametrize("name", list(FUNCTIONS))
def test_per_state_params_give_each_state_its_own_parameters_in_both(modules, name):
    """params of shape (B, n) (gravity (B,)) with inputs (B, core): numpy and the
    bindings agree, and state i equals a call with state i's inputs and parameters."""
    fn = FUNCTIONS[name]
    rng = np.random.default_rng(SEED + h.seed_of(name))
    batch = 3
    args = valid_args(fn, rng, (batch,))
    params = per_state_params(modules, rng, batch)
    results = {}
    for label, mod in modules.both():
        res = outcome(mod, fn, args, params)
        assert res[0] == "ok", f"{label}: {fn.name} refused per-state params: {res}"
        results[label] = res[1]
        for i in range(batch):
            single = outcome(mod, fn, {k: v[i] for k, v in args.items()}, row(params, i))
            assert single[0] == "ok", single
            assert_close([o[i] for o in res[1]], single[1], f"{label}: {fn.name} state {i}")
    assert_close(results["bindings"], results["numpy"], f"{fn.name}: bindings vs numpy")


def test_params_broadcast_against_the_inputs_in_both(modules):
    """Per-state params with one q give a batch; one params with batched q likewise."""
    rng = np.random.default_rng(SEED)
    fn = FUNCTIONS["forward_dynamics"]
    args = valid_args(fn, rng)
    params = per_state_params(modules, rng, 4)
    out = {label: outcome(mod, fn, args, params) for label, mod in modules.both()}
    for label, res in out.items():
        assert res[0] == "ok" and res[1][0].shape == (4, N), (label, res)
        for i in range(4):
            assert_close([res[1][0][i]], outcome(getattr(modules, label), fn, args, row(params, i))[1], label)
    assert_close(out["bindings"][1], out["numpy"][1], "bindings vs numpy")


def test_ints_lists_and_fractions_are_accepted_alike(modules):
    fn = FUNCTIONS["gravity_torque"]
    default = modules.numpy.DEFAULT_PARAMS
    exact = default._replace(length=[Fraction(1, 3)] * N, mass=[3, 3, 3], gravity=np.float32(9.81))
    for q in ([0, 1, 2], (0.0, Fraction(1, 2), 2), np.array([0, 1, 2], dtype=np.int32)):
        results = {label: outcome(mod, fn, {"q": q}, exact) for label, mod in modules.both()}
        assert results["numpy"][0] == results["bindings"][0] == "ok", results
        assert_close(results["bindings"][1], results["numpy"][1], f"q = {q!r}")


def test_the_documented_messages_are_the_ones_raised(modules):
    """docs/c_api.md quotes three messages; both modules raise exactly those."""
    doc = (h.ROOT / "docs" / "c_api.md").read_text(encoding="utf-8")
    section = doc[doc.index("## Python arguments") : doc.index("## Entry points with the joint sines")]
    quoted = re.findall(r"`(gravity_torque: [^`]+)`", section)
    default = modules.numpy.DEFAULT_PARAMS
    fn = FUNCTIONS["gravity_torque"]
    calls = [
        ({"q": [0.1, 0.2, 0.3]}, default._replace(length=(0.3,) * (N + 1))),
        ({"q": ["0.1", "0.2", "0.3"]}, None),
        ({"q": np.zeros((5, N))}, default._replace(mass=np.ones((4, N)))),
    ]
    assert len(quoted) == len(calls), quoted
    for text, (args, params) in zip(quoted, calls):
        for label, mod in modules.both():
            assert outcome(mod, fn, args, params) == ("error", "ValueError", text), label
