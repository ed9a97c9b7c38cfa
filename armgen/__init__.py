"""Shared plumbing of the armgen toolchain: output folders, input files."""
