"""A 4-link arm with unequal links (robots/planar4.yaml) goes through the same
pipeline: `python -m derive --robot ... --out DIR` generates it, the C
compiles cleanly with both compilers in float and double, and every function
in every target equals the SymPy expression at 200 seeded states."""

from __future__ import annotations

import codegen_helpers as h
import pytest

ARM4_FUNCTIONS = [fn.name for fn in h.module_spec(h.ARM4).functions]


@pytest.fixture(scope="session")
def arm4_targets(arm4_generated, tmp_path_factory):
    return h.TargetSet(h.ARM4, arm4_generated, tmp_path_factory.mktemp("arm4_builds"))


def test_arm4_generates_every_target(arm4_generated):
    """Exactly the files the API manifest names (every target, one CasADi file per spec function), the
    manifest and the folder's armgen manifest; a target not written, or a stray file, fails by name."""
    api = h.api_manifest(arm4_generated, "arm4")
    files = dict(api["files"])
    casadi_dir = files.pop("casadi_functions")
    expected = set(files.values()) | {"api/arm4.json", ".armgen/derive-arm4.json"}
    expected |= {f"{casadi_dir}/{name}.casadi" for name in ARM4_FUNCTIONS}
    assert "c/arm4.c" in expected and "python/arm4_c.py" in expected, sorted(expected)
    found = {str(p.relative_to(arm4_generated)) for p in arm4_generated.rglob("*") if p.is_file()}
    assert found == expected, f"missing {sorted(expected - found)}, unexpected {sorted(found - expected)}"
    assert "manipulability_report" not in ARM4_FUNCTIONS, "the report's closed form is for 3 links only"


@pytest.mark.parametrize("cc", [c for c in ("gcc", "clang") if h.have(c)])
def test_arm4_c_compiles_without_warnings(arm4_generated, tmp_path, cc):
    jobs = []
    for real in ("double", "float"):
        for fold in (False, True):
            for source in ("arm4.c", "arm4_batch.c", "arm4_check.c"):
                jobs.append(
                    [
                        cc,
                        *h.STRICT,
                        "-O1",
                        *h.build_flags("ARM4", real, fold),
                        "-c",
                        arm4_generated / "c" / source,
                        "-o",
                        tmp_path / f"{real}{fold}{source}.o",
                    ]
                )
    h.compile_all(jobs)


@pytest.mark.parametrize("target", h.TARGETS)
@pytest.mark.parametrize("name", ARM4_FUNCTIONS)
def test_arm4_function_equals_sympy_expression_at_200_states(arm4_targets, target, name):
    h.check_target(arm4_targets, h.ARM4, target, name)
