"""The manifest's cffi declarations ("cdef" of api/<robot>.json, which the bindings and the tests load)
are the generated headers' declarations.

Oracle: the C preprocessor's output of <robot>.h and <robot>_batch.h (the headers a C user compiles
against), parsed with pycparser (cffi's own C parser) and compared declaration by declaration, with
the types printed back by pycparser's generator, against the same parse of the manifest's cdef.
"""

from __future__ import annotations

import codegen_helpers as h
import pytest
from pycparser import c_ast, c_generator, c_parser

ROBOT = "arm3"
# size_t, which <stddef.h> declares with compiler extensions pycparser does not parse: the
# preprocessor is given this stand-in instead of the system headers.
FAKE_STDDEF = "typedef unsigned long size_t;\n"


def declarations(text: str) -> dict[str, str]:
    """{declared name: the declaration printed by pycparser} of C declarations (typedefs, prototypes)."""
    ast = c_parser.CParser().parse(text)
    gen = c_generator.CGenerator()
    out = {}
    for node in ast.ext:
        assert isinstance(node, (c_ast.Decl, c_ast.Typedef)), f"not a declaration: {gen.visit(node)}"
        assert node.name not in out, f"{node.name} declared twice"
        out[node.name] = gen.visit(node)
    return out


@pytest.mark.parametrize("real", ["double", "float"])
def test_manifest_cdef_declares_exactly_what_the_headers_declare(tmp_path, real):
    """Every typedef and prototype of <robot>.h and <robot>_batch.h (scalar, batch and _sc entry points,
    the params and observer-state structs) is in the manifest's cdef with the same type, and the cdef
    declares nothing else; a dropped, renamed or retyped declaration on either side shows here by name."""
    (tmp_path / "stddef.h").write_text(FAKE_STDDEF)
    c_dir = h.GENERATED / "c"
    macro = ROBOT.upper()
    header = h.run(
        ["gcc", "-E", "-P", "-nostdinc", "-I", tmp_path, f"-D{macro}_REAL={real}", c_dir / f"{ROBOT}_batch.h"]
    ).stdout
    want = declarations(header)
    cdef = h.run(["gcc", "-E", "-P", "-"], input=FAKE_STDDEF + h.manifest_cdef(c_dir, ROBOT, real)).stdout
    got = declarations(cdef)  # the preprocessor only strips the comments here
    assert len(want) >= 2 * len(h.api_manifest(h.GENERATED, ROBOT)["functions"]), (
        f"the preprocessed headers declare only {sorted(want)}"
    )
    missing = sorted(set(want) - set(got))
    extra = sorted(set(got) - set(want))
    assert not missing, f"declared in the headers but not in the manifest's cdef: {missing}"
    assert not extra, f"declared in the manifest's cdef but not in the headers: {extra}"
    differ = {name: (got[name], want[name]) for name in want if got[name] != want[name]}
    assert not differ, "declared differently (cdef, header): " + "; ".join(
        f"{name}: {pair[0]!r} vs {pair[1]!r}" for name, pair in list(differ.items())[:3]
    )
