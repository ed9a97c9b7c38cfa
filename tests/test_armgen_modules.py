"""armgen.modules.import_generated, the one loader of generated modules: a good
file imports without touching sys.path or sys.modules; a missing or broken
file is refused in one line naming the file."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from sim_helpers import ROOT

from armgen.modules import GeneratedModuleError, import_generated

ARM3_PY = ROOT / "generated" / "python" / "arm3.py"


def test_generated_module_imports_without_registering():
    """The shipped numpy module imports and computes (fk at q = 0 is the summed lengths); when it fails,
    the loader returned nothing usable or left the module in sys.modules / its folder on sys.path."""
    path_before = list(sys.path)
    module = import_generated(ARM3_PY, "_test_modules_arm3")
    x = module.fk(np.zeros(3))
    assert x[0] == pytest.approx(sum(module.DEFAULT_PARAMS.length)) and x[1] == pytest.approx(0.0)
    assert "_test_modules_arm3" not in sys.modules and sys.path == path_before
    assert import_generated(ARM3_PY) is not module  # two loads, two modules: nothing cached


@pytest.mark.parametrize("case", ["missing", "folder", "syntax", "raises"])
def test_missing_or_broken_module_is_one_line(tmp_path, case):
    """A missing file, a folder, a syntax error and a module that raises on import each give one
    GeneratedModuleError line starting with the file; when it fails, the message names another file,
    spans lines, or the raw error escaped."""
    path = tmp_path / "arm9.py"
    if case == "folder":
        path.mkdir()
    elif case == "syntax":
        path.write_text("def f(:\n    pass\n")
    elif case == "raises":
        path.write_text("raise RuntimeError('line one\\nline two')\n")
    with pytest.raises(GeneratedModuleError) as err:
        import_generated(path)
    message = str(err.value)
    assert message.startswith(f"{path}: <module>: ") and "\n" not in message
    want = {
        "missing": "no such file",
        "folder": "is a folder",
        "syntax": "SyntaxError",
        "raises": "RuntimeError: line one\\nline two",
    }[case]
    assert want in message
