"""The generated C builds cleanly and survives hostile inputs.

- gcc and clang, -std=c99 -pedantic -Wall -Wextra -Wconversion
  -Wdouble-promotion -Wshadow -Werror, in float and double, with parameters
  from the struct and folded in;
- a float build calls sinf/cosf/sqrtf and never promotes to double (checked
  on the object's undefined symbols: no sin/cos/sqrt);
- the generated checker under AddressSanitizer + UndefinedBehaviorSanitizer:
  >= 100,000 calls with random, singular (q2 = 0, q3 = 0, stretched, folded),
  huge-angle and NaN/Inf inputs; no report, and every call with finite
  inputs returns finite outputs.
"""

from __future__ import annotations

import re
import subprocess

import codegen_helpers as h
import pytest

ROBOT = "arm3"
C_DIR = h.GENERATED / "c"
COMPILERS = [cc for cc in ("gcc", "clang") if h.have(cc)]
CHECK_ROUNDS = 4000  # x (number of functions) calls: > 100,000
CHECK_SEED = 20240613


def test_both_compilers_are_available():
    assert COMPILERS == ["gcc", "clang"], f"need gcc and clang for the build checks, found {COMPILERS}"


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
@pytest.mark.parametrize("real", ["double", "float"])
@pytest.mark.parametrize("cc", COMPILERS)
def test_generated_c_compiles_without_warnings(tmp_path, cc, real, fold):
    for source in (f"{ROBOT}.c", f"{ROBOT}_batch.c", f"{ROBOT}_check.c"):
        h.run(
            [
                cc,
                *h.STRICT,
                "-O2",
                *h.build_flags(ROBOT.upper(), real, fold),
                "-c",
                C_DIR / source,
                "-o",
                tmp_path / f"{source}.o",
            ]
        )


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
def test_float_build_uses_single_precision_math_only(tmp_path, fold):
    obj = tmp_path / "arm3_float.o"
    h.run(
        [
            "gcc",
            *h.STRICT,
            "-O2",
            "-fno-builtin",
            *h.build_flags(ROBOT.upper(), "float", fold),
            "-c",
            C_DIR / f"{ROBOT}.c",
            "-o",
            obj,
        ]
    )
    undefined = set(h.run(["nm", "-u", obj]).stdout.split()) - {"U"}
    double_math = sorted(undefined & {"sin", "cos", "sqrt", "fabs", "pow"})
    assert not double_math, f"float build calls double-precision {double_math}; undefined symbols {sorted(undefined)}"
    assert {"sinf", "cosf"} <= undefined, f"float build does not call sinf/cosf: {sorted(undefined)}"


def test_folded_build_does_not_read_the_parameter_struct():
    text = (C_DIR / f"{ROBOT}.c").read_text(encoding="utf-8")
    folded_bodies = re.findall(r"#ifdef ARM3_FOLD_PARAMS\n(.*?)#else", text, flags=re.S)
    assert len(folded_bodies) >= 25, f"expected one folded body per function, found {len(folded_bodies)}"
    readers = [b for b in folded_bodies if "p->" in b]
    assert not readers, f"{len(readers)} folded bodies read p->..., e.g.\n{readers[0][:400]}"


@pytest.fixture(scope="module")
def sanitized_checkers(tmp_path_factory):
    out = tmp_path_factory.mktemp("sanitized")
    builds, jobs = {}, []
    for real in ("double", "float"):
        for fold in (False, True):
            exe = out / f"check_{real}_{'folded' if fold else 'params'}"
            jobs.append(
                [
                    "gcc",
                    *h.STRICT,
                    "-O1",
                    "-g",
                    "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=all",
                    "-fno-omit-frame-pointer",
                    *h.build_flags(ROBOT.upper(), real, fold),
                    C_DIR / f"{ROBOT}.c",
                    C_DIR / f"{ROBOT}_check.c",
                    "-o",
                    exe,
                    "-lm",
                ]
            )
            builds[real, fold] = exe
    h.compile_all(jobs)
    return builds


@pytest.mark.parametrize("fold", [False, True], ids=["params", "folded"])
@pytest.mark.parametrize("real", ["double", "float"])
def test_sanitized_random_singular_huge_and_nonfinite_inputs_give_finite_outputs(sanitized_checkers, real, fold):
    exe = sanitized_checkers[real, fold]
    env = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0", "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    proc = subprocess.run(
        [str(exe), str(CHECK_ROUNDS), str(CHECK_SEED)], capture_output=True, text=True, env=env, timeout=600
    )
    summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    assert proc.returncode == 0, f"checker failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}"
    assert "runtime error" not in proc.stderr and "ERROR: AddressSanitizer" not in proc.stderr, proc.stderr[-4000:]
    m = re.search(r"(\d+) calls with finite inputs, (\d+) with NaN/Inf inputs, (\d+) failures", summary)
    assert m, f"unexpected checker output: {proc.stdout[-500:]}"
    finite, nonfinite, failures = map(int, m.groups())
    assert finite + nonfinite >= 100_000, f"only {finite + nonfinite} calls"
    assert nonfinite >= 5_000, f"only {nonfinite} calls with NaN/Inf inputs"
    assert failures == 0, proc.stdout[-2000:]
