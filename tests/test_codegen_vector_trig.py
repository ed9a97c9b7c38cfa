"""The vector-trig host builds (-DARM3_VECTOR_TRIG=sleef and =mvec, docs/c_api.md) against libm and
the scalar build, each test once per library:

- their joint sin/cos (the generated arm3_joint_sincos: one Sleef_sincosd4_u10avx2 call, or glibc
  libmvec's _ZGVdN4v_sin and _ZGVdN4v_cos) are within the library's documented bound (SLEEF 1.0 ulp,
  libmvec 4 ulp) of the exact values (mpmath, 200 bits) on seeded angles up to the scenario bound
  1e3 rad, multiples of pi/2, subnormals, +-0 (sign kept), and NaN/Inf -> NaN; glibc's sin/cos, the
  scalar build's, are within 1 ulp on the same inputs;
- a vector-build entry point is exactly its _sc body fed with those sines and cosines;
- model_terms and forward_dynamics of the vector build differ from the scalar ones (the same _sc
  program at libm's sines) by no more than the bound those ulp bounds imply: per output,
  sum_i |dy/ds_i| (b + 1) ulp(sin q_i) + |dy/dc_i| (b + 1) ulp(cos q_i), b the library's bound, plus
  each double evaluation's own rounding (measured against the same program in 80-bit extended
  precision);
- the default build has no trace of either library, and a build without AVX2 (or FMA, for SLEEF) or
  with an unknown library is refused with one #error line.
Skipped (with the reason) where the CPU lacks AVX2/FMA, or <sleef.h> (libsleef-dev) or libmvec is missing.
"""

from __future__ import annotations

import ctypes
import math
import subprocess
from pathlib import Path

import codegen_helpers as h
import mpmath
import numpy as np
import pytest

C_DIR = h.GENERATED / "c"
N = 3
SEED = 20240913
FLAGS = ["-std=c99", "-O2", "-mavx2", "-mfma", "-fPIC", "-shared", "-Wl,-Bsymbolic", f"-I{C_DIR}"]
# Each library's documented bound: SLEEF's for Sleef_sincosd4_u10 (|a| <= 1e299); glibc's for libmvec
# ("maximum 4 ulps", NEWS of glibc 2.22, where libmvec came in).
LIBRARY_ULP = {"sleef": 1.0, "mvec": 4.0}
LINK = {"sleef": ["-lsleef", "-lm"], "mvec": ["-lmvec", "-lm"]}
LIBM_ULP = 1.0  # glibc's sin/cos, checked below on the same inputs
PROBE = """#include "arm3.c"
#ifdef ARM3_VECTOR_TRIG
void probe_sincos(const double q[3], double s[3], double c[3])
{
    double a[ARM3_VECTOR_LANES], b[ARM3_VECTOR_LANES];
    int i;
    arm3_joint_sincos(q, a, b);
    for (i = 0; i < 3; ++i) {
        s[i] = a[i];
        c[i] = b[i];
    }
}
#endif
"""


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    return {w for line in text.splitlines() if line.startswith("flags") for w in line.split(":", 1)[1].split()}


def _missing(library: str) -> str | None:
    """Why the vector build with this library cannot run here, or None."""
    if not {"avx2", "fma"} <= _cpu_flags():
        return "vector trig needs a CPU with avx2 and fma"
    if library == "sleef":
        proc = subprocess.run(
            ["gcc", "-E", "-x", "c", "-"], input="#include <sleef.h>\n", capture_output=True, text=True
        )
        return None if proc.returncode == 0 else "no <sleef.h> (libsleef-dev)"
    found = h.run(["gcc", "-print-file-name=libmvec.so"]).stdout.strip()
    return None if Path(found).is_absolute() and Path(found).exists() else "no libmvec (glibc on x86-64)"


LIBRARIES = [
    pytest.param(name, marks=pytest.mark.skipif(bool(_missing(name)), reason=str(_missing(name)))) for name in LINK
]


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    """scalar, vector (one per library available here) and 80-bit builds of the generated arm3.c
    (+ the joint-sincos probe), same flags."""
    d = tmp_path_factory.mktemp("vector_trig")
    (d / "probe.c").write_text(PROBE)
    builds = [("scalar", [], ["-lm"]), ("ext", ["-DARM3_REAL=__float80"], ["-lm"])]
    builds += [(lib, [f"-DARM3_VECTOR_TRIG={lib}"], LINK[lib]) for lib in LINK if not _missing(lib)]
    out = {}
    for name, extra, libs_ in builds:
        h.run(["gcc", *FLAGS, *extra, d / "probe.c", "-o", d / f"{name}.so", *libs_])
        out[name] = ctypes.CDLL(str(d / f"{name}.so"))
    return out


def _p(a: np.ndarray):
    return ctypes.c_void_p(a.ctypes.data)


def _params(lib, dtype) -> np.ndarray:
    p = np.zeros(4 * N + 1, dtype=dtype)
    lib.arm3_params_default(_p(p))
    return p


def _probe(lib, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s, c = np.zeros(N), np.zeros(N)
    lib.probe_sincos(_p(np.ascontiguousarray(q, dtype=float)), _p(s), _p(c))
    return s, c


def _angles() -> np.ndarray:
    """Seeded angles up to the scenario bound, multiples of pi/2 (argument reduction), edges."""
    rng = np.random.default_rng(SEED)
    edges = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308 / 3, 1e-300, 1e3, -1e3, math.pi, -math.pi / 2]
    halves = [k * math.pi / 2 for k in range(1, 637)]  # up to 1e3 rad
    q = np.concatenate([rng.uniform(-1e3, 1e3, 900), rng.uniform(-math.pi, math.pi, 300), edges, halves])
    return np.concatenate([q, np.zeros((-len(q)) % N)])


def _ulp_error(got: float, exact) -> float:
    """|got - exact| in units of the last place of exact (the subnormal spacing 2^-1074 at the bottom)."""
    if exact == 0:
        return 0.0 if got == 0 else math.inf
    e = max(int(mpmath.floor(mpmath.log(abs(exact), 2))), -1022)
    return float(abs(mpmath.mpf(got) - exact) / mpmath.ldexp(1, e - 52))


@pytest.mark.parametrize("library", LIBRARIES)
def test_vector_sincos_within_library_ulp_bound_and_libm_within_one_ulp(libs, library):
    """Every joint sine and cosine of the vector build is within its library's documented bound of the
    exact value (SLEEF 1.0 ulp, libmvec 4 ulp; libm's, the scalar build's, within 1 ulp) on 1,848
    seeded and edge angles with |q| <= 1e3; sin(+-0) keeps the sign of zero. Fails if lanes are mixed
    up, sin and cos swapped, a less accurate SLEEF variant (u35) is used, or the padding lane leaks
    into a joint."""
    q = _angles()
    mpmath.mp.prec = 200
    worst_vector = worst_libm = 0.0
    for k in range(0, len(q), N):
        s, c = _probe(libs[library], q[k : k + N])
        for i in range(N):
            x = mpmath.mpf(float(q[k + i]))
            es, ec = mpmath.sin(x), mpmath.cos(x)
            worst_vector = max(worst_vector, _ulp_error(s[i], es), _ulp_error(c[i], ec))
            worst_libm = max(worst_libm, _ulp_error(math.sin(q[k + i]), es), _ulp_error(math.cos(q[k + i]), ec))
            if q[k + i] == 0:
                assert math.copysign(1, s[i]) == math.copysign(1, q[k + i]) and c[i] == 1.0, (q[k + i], s[i], c[i])
    bound = LIBRARY_ULP[library]
    assert worst_vector <= bound, f"{library} sin/cos {worst_vector:.3f} ulp from exact > {bound}"
    assert worst_libm <= LIBM_ULP, f"libm sin/cos {worst_libm:.3f} ulp from exact > {LIBM_ULP}"


@pytest.mark.parametrize("library", LIBRARIES)
def test_vector_sincos_maps_nan_and_inf_to_nan_per_lane(libs, library):
    """NaN, +Inf and -Inf angles give NaN sine and cosine in their own lane only (the others finite and
    equal to the lane-alone result): a non-finite joint cannot hide, nor spill into another joint."""
    for bad in (math.nan, math.inf, -math.inf):
        for lane in range(N):
            q = np.array([0.3, -1.2, 2.5])
            alone_s, alone_c = _probe(libs[library], q)
            q[lane] = bad
            s, c = _probe(libs[library], q)
            assert math.isnan(s[lane]) and math.isnan(c[lane]), (bad, lane, s, c)
            others = [i for i in range(N) if i != lane]
            assert np.array_equal(s[others], alone_s[others]) and np.array_equal(c[others], alone_c[others])


def _model_terms(lib, sc, q, dq, p, dtype):
    outs = [np.zeros(n, dtype=dtype) for n in (3, 3 * N, N * N, N, N)]
    if sc is None:
        lib.arm3_model_terms(_p(q), _p(dq), _p(p), *map(_p, outs))
    else:
        lib.arm3_model_terms_sc(_p(sc[0]), _p(sc[1]), _p(q), _p(dq), _p(p), *map(_p, outs))
    return np.concatenate(outs)


def _forward_dynamics(lib, sc, q, dq, tau, p, dtype):
    out = np.zeros(N, dtype=dtype)
    if sc is None:
        lib.arm3_forward_dynamics(_p(q), _p(dq), _p(tau), _p(p), _p(out))
    else:
        lib.arm3_forward_dynamics_sc(_p(sc[0]), _p(sc[1]), _p(q), _p(dq), _p(tau), _p(p), _p(out))
    return out


def _states(count: int):
    rng = np.random.default_rng(SEED + 1)
    for _ in range(count):
        yield rng.uniform(-1e3, 1e3, N), rng.uniform(-2, 2, N), rng.uniform(-5, 5, N)


@pytest.mark.parametrize("library", LIBRARIES)
def test_vector_entry_points_are_the_sc_bodies_at_the_vector_trig(libs, library):
    """The vector build's model_terms, forward_dynamics and fk from q equal, bit for bit, the scalar
    build's _sc entries fed with the vector sines and cosines: the build flag only swaps the trig.
    Fails if a plain entry routes to the wrong _sc body or passes its arguments in another order."""
    v, s = libs[library], libs["scalar"]
    p = _params(s, float)
    for q, dq, tau in _states(300):
        trig = _probe(v, q)
        assert np.array_equal(_model_terms(v, None, q, dq, p, float), _model_terms(s, trig, q, dq, p, float))
        assert np.array_equal(
            _forward_dynamics(v, None, q, dq, tau, p, float), _forward_dynamics(s, trig, q, dq, tau, p, float)
        )
        a, b = np.zeros(3), np.zeros(3)
        v.arm3_fk(_p(q), _p(p), _p(a))
        s.arm3_fk_sc(_p(trig[0]), _p(trig[1]), _p(q), _p(p), _p(b))
        assert np.array_equal(a, b)


def _ulp(x: np.ndarray) -> np.ndarray:
    return np.spacing(np.abs(x))


@pytest.mark.parametrize("library", LIBRARIES)
def test_vector_build_within_bound_implied_by_the_ulp_bounds(libs, library):
    """model_terms and forward_dynamics of the vector build differ from the scalar path (the same _sc
    program at libm's sines; for model_terms that is the scalar build's model_terms itself, bit for
    bit) by at most sum_i |dy/ds_i| (b + 1) ulp(sin q_i) + |dy/dc_i| (b + 1) ulp(cos q_i), the
    sensitivity from the 80-bit build by central differences, plus each double evaluation's rounding
    measured against the 80-bit build, plus that build's own rounding (ops x 2^-64 of the largest
    output), b the library's bound. Fails if the vector trig is off by more than its ulp bound at any
    joint."""
    v, s, x = libs[library], libs["scalar"], libs["ext"]
    p, pe = _params(s, float), _params(x, np.longdouble)
    budget = LIBRARY_ULP[library] + LIBM_ULP
    step = np.longdouble(2.0) ** -20
    worst = {"model_terms": 0.0, "forward_dynamics": 0.0}
    for q, dq, tau in _states(200):
        libm = (np.array([math.sin(a) for a in q]), np.array([math.cos(a) for a in q]))
        vector = _probe(v, q)
        qe, dqe, taue = (np.asarray(a, dtype=np.longdouble) for a in (q, dq, tau))
        for name, ops, dbl, ext, plain in (
            (
                "model_terms",
                109,
                lambda lib, sc: _model_terms(lib, sc, q, dq, p, float),
                lambda sc: _model_terms(x, sc, qe, dqe, pe, np.longdouble),
                lambda: _model_terms(s, None, q, dq, p, float),
            ),
            (
                "forward_dynamics",
                134,
                lambda lib, sc: _forward_dynamics(lib, sc, q, dq, tau, p, float),
                lambda sc: _forward_dynamics(x, sc, qe, dqe, taue, pe, np.longdouble),
                lambda: _forward_dynamics(s, None, q, dq, tau, p, float),
            ),
        ):
            y_vec, y_sc = dbl(v, None), dbl(s, libm)
            if name == "model_terms":
                assert np.array_equal(plain(), y_sc)
            at = lambda sc: ext(tuple(np.asarray(a, dtype=np.longdouble) for a in sc))  # noqa: E731
            first_order = np.zeros_like(y_vec)
            for which in (0, 1):
                for i in range(N):
                    up = [np.asarray(a, dtype=np.longdouble).copy() for a in libm]
                    down = [a.copy() for a in up]
                    up[which][i] += step
                    down[which][i] -= step
                    slope = (at(up) - at(down)) / (2 * step)
                    first_order += np.abs(slope.astype(float)) * budget * _ulp(np.array([libm[which][i]]))[0]
            ext_vector, ext_libm = at(vector), at(libm)
            rounding = np.abs(y_vec - ext_vector).astype(float) + np.abs(y_sc - ext_libm).astype(float)
            ext_noise = 2 * ops * 2.0**-64 * float(np.max(np.abs(ext_libm)))
            bound = first_order + rounding + ext_noise
            diff = np.abs(y_vec - y_sc)
            assert np.all(diff <= bound), (name, q, diff, bound)
            worst[name] = max(worst[name], float(np.max(diff / np.maximum(bound, 1e-300))))
    assert all(w <= 1 for w in worst.values()), worst


def test_default_build_has_no_vector_library(tmp_path):
    """Without -DARM3_VECTOR_TRIG the generated arm3.c preprocesses to code naming no SLEEF or libmvec
    function, header or AVX intrinsic, and its object needs no Sleef_ or _ZGV symbol: the firmware's
    C99 build is unchanged."""
    text = h.run(["gcc", "-std=c99", "-E", "-P", f"-I{C_DIR}", C_DIR / "arm3.c"]).stdout
    for word in ("Sleef", "sleef.h", "_ZGV", "immintrin", "_mm256"):
        assert word not in text, word
    obj = tmp_path / "arm3.o"
    h.run(["gcc", *h.STRICT, "-O2", "-c", C_DIR / "arm3.c", "-o", obj])
    undefined = h.run(["nm", "-u", obj]).stdout
    assert "Sleef" not in undefined and "_ZGV" not in undefined, undefined


@pytest.mark.parametrize(
    "flags, message",
    [
        (["-DARM3_VECTOR_TRIG=sleef", "-mno-avx2"], "ARM3_VECTOR_TRIG=sleef needs AVX2 and FMA"),
        (["-DARM3_VECTOR_TRIG=sleef", "-mavx2", "-mno-fma"], "ARM3_VECTOR_TRIG=sleef needs AVX2 and FMA"),
        (["-DARM3_VECTOR_TRIG=mvec", "-mno-avx2"], "ARM3_VECTOR_TRIG=mvec needs AVX2"),
        (["-DARM3_VECTOR_TRIG=svml", "-mavx2", "-mfma"], "ARM3_VECTOR_TRIG: unknown vector trig library"),
        (["-DARM3_VECTOR_TRIG", "-mavx2", "-mfma"], "ARM3_VECTOR_TRIG: unknown vector trig library"),
        (["-DARM3_VECTOR_TRIG=mvec", "-mavx2", "-DARM3_REAL=int"], "ARM3_VECTOR_TRIG needs ARM3_REAL double or float"),
    ],
    ids=["sleef-no-avx2", "sleef-no-fma", "mvec-no-avx2", "unknown-library", "no-library", "integer-real"],
)
def test_vector_trig_refused_with_one_line(tmp_path, flags, message):
    """A vector-trig build the compiler target cannot run (no AVX2, or no FMA for SLEEF), that names
    another library or none, or of an integer type stops at one #error line saying so, before any
    library header is read."""
    proc = subprocess.run(
        ["gcc", "-std=c99", "-c", *flags, f"-I{C_DIR}", str(C_DIR / "arm3.c"), "-o", str(tmp_path / "x.o")],
        capture_output=True,
        text=True,
    )
    errors = [line for line in proc.stderr.splitlines() if ": error:" in line]
    assert proc.returncode != 0 and len(errors) == 1 and message in errors[0], proc.stderr
