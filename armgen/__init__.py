"""Shared plumbing of the armgen toolchain: output folders, input files."""

# The package version, defined here only: pyproject.toml reads it (dynamic = ["version"]) and
# tests/test_version.py checks that CHANGELOG.md's newest release is this one.
__version__ = "0.1.0"
