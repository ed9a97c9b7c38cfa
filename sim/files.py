"""Atomic single-file writes, for the writers that take a path (trajectory CSV, figures).

The file is written beside its destination and renamed, so a failed or
interrupted write leaves the previous file or none, never half of one. Whole
outputs (several files, a folder) go through armgen.output's transactions.
"""

from armgen.output import atomic_file as atomic_path

__all__ = ["atomic_path"]
