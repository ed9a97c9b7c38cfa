"""Shared pytest setup: only generic things belong here.

The repository root goes on sys.path so that `import derive` (and later the
generated packages) works however pytest is started (`pytest`, `python -m
pytest`, from any directory).
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
