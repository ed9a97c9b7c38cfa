"""Where armgen's own files are: a source checkout, or the installed package.

Run from a checkout (the repository), the templates, robot files and
scenarios are the repository's and builds go to its build/ folder. Installed
(`pip install .`), the same files ship inside the package under
armgen/data/ with the repository's relative layout (so a scenario's
``robot: ../../robots/planar3.yaml`` still resolves), and builds go to a
per-user cache ($ARMGEN_BUILD, else $XDG_CACHE_HOME/armgen, else
~/.cache/armgen). Nothing here depends on the current directory.
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
_REPO = PACKAGE.parent
# A checkout has the project file and the templates beside the package.
CHECKOUT: Path | None = _REPO if (_REPO / "pyproject.toml").is_file() and (_REPO / "templates").is_dir() else None
DATA = PACKAGE / "data"


def source_root() -> Path:
    """The folder holding templates/, robots/, sim/scenarios/, ... (the repository, or armgen/data)."""
    return CHECKOUT if CHECKOUT is not None else DATA


def resource(relative: str) -> Path:
    """A file or folder of armgen's own, named as in the repository (e.g. "robots/planar3.yaml")."""
    return source_root() / relative


def build_root() -> Path:
    """Where armgen builds libraries and caches derivations (never a folder a user named)."""
    explicit = os.environ.get("ARMGEN_BUILD")
    if explicit:
        return Path(explicit).resolve()
    if CHECKOUT is not None:
        return CHECKOUT / "build"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache).resolve() / "armgen"


def source_relative(path) -> str:
    """A path as generated files name it: relative to the source root when inside it, else its file
    name, so no output depends on where armgen runs from."""
    path = Path(path).resolve()
    try:
        return path.relative_to(source_root()).as_posix()
    except ValueError:
        return path.name


__all__ = ["CHECKOUT", "DATA", "PACKAGE", "build_root", "resource", "source_relative", "source_root"]
