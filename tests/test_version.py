"""The package version is written once (armgen.__version__): pyproject.toml takes it from there,
and CHANGELOG.md's newest release is that version."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

import armgen

ROOT = Path(__file__).resolve().parents[1]
RELEASE = re.compile(r"^## \[(?P<version>[^\]]+)\](?: - (?P<date>\d{4}-\d{2}-\d{2}))?\s*$", re.M)


def test_changelog_newest_release_is_the_package_version():
    """The first '## [x.y.z] - date' heading after [Unreleased] equals armgen.__version__; fails when a
    release is added to one and not the other."""
    headings = RELEASE.findall((ROOT / "CHANGELOG.md").read_text(encoding="utf-8"))
    assert headings and headings[0][0] == "Unreleased", f"CHANGELOG.md must open with [Unreleased], got {headings[:1]}"
    released = headings[1:]
    assert released, "CHANGELOG.md lists no release"
    version, date = released[0]
    assert date, f"CHANGELOG.md: release [{version}] has no date"
    assert version == armgen.__version__, (
        f"CHANGELOG.md's newest release is {version}, armgen.__version__ is {armgen.__version__}"
    )


def test_pyproject_reads_the_version_from_armgen():
    """pyproject.toml writes no version of its own: it is dynamic, read from armgen.__version__ by
    setuptools' own attribute reader (static, without importing the package)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert "version" not in project["project"], "pyproject.toml sets a version of its own"
    assert "version" in project["project"].get("dynamic", [])
    attr = project["tool"]["setuptools"]["dynamic"]["version"]["attr"]
    expand = pytest.importorskip("setuptools.config.expand")  # what pip install . runs for attr:
    assert expand.read_attr(attr, root_dir=str(ROOT)) == armgen.__version__
