"""Generated Python modules imported from their files: the one loader.

Generated modules (``<out>/python/<robot>.py``, ``<robot>_c.py``,
``<out>/casadi/<robot>_casadi.py``) live in output folders, not on sys.path;
every tool and test imports them through :func:`import_generated`, which
neither changes sys.path nor registers the module in sys.modules (two robots
with one file name, or one file imported twice, never collide).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from .yaml_input import display_path, one_line


class GeneratedModuleError(ImportError):
    """A generated module that is missing or does not import; the message is one line: FILE: <module>: PROBLEM."""


def import_generated(path, name: str | None = None):
    """The module executed from the file at `path` (named `name`, default ``_armgen_<stem>``)."""
    path = Path(path)
    where = f"{display_path(path)}: <module>"
    if not path.is_file():
        problem = "is a folder, not a module file" if path.is_dir() else "no such file"
        raise GeneratedModuleError(f"{where}: {problem} (generate it: python -m derive --robot ROBOT --out DIR)")
    spec = importlib.util.spec_from_file_location(name or f"_armgen_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise GeneratedModuleError(f"{where}: not a Python module file (it must end in .py)")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # any failure of a broken file is its problem, reported in one line
        raise GeneratedModuleError(
            f"{where}: does not import: {type(exc).__name__}: {one_line(str(exc))} (regenerate it)"
        ) from exc
    return module


__all__ = ["GeneratedModuleError", "import_generated"]
