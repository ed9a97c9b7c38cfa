"""Parse the step driver's output (protocol in firmware/main.c).

Values arrive as IEEE bit patterns in hex, 8 digits for float and 16 for
double, so nothing is lost to decimal printing on either side.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class OutputError(ValueError):
    """The driver's output is malformed or incomplete; one line naming where."""


@dataclass
class DriverOutput:
    origin: str  # what produced it (for messages)
    header: dict[str, str]
    regions: list[tuple[int, str]] = field(default_factory=list)  # (step, label) in run order
    values: dict[tuple[int, str], np.ndarray] = field(default_factory=dict)
    stack: dict[str, int] = field(default_factory=dict)

    @property
    def steps(self) -> int:
        return int(self.header["steps"])

    @property
    def real_bytes(self) -> int:
        return int(self.header["real_bytes"])

    @property
    def folded(self) -> bool:
        return self.header["fold"] == "1"

    def labels(self) -> list[str]:
        """Output labels in first-seen order."""
        seen: dict[str, None] = {}
        for _, label in self.values:
            seen.setdefault(label)
        return list(seen)

    def series(self, label: str) -> tuple[np.ndarray, np.ndarray]:
        """(steps, values) of one label: steps (k,), values (k, width) as float64."""
        keys = sorted(step for step, lab in self.values if lab == label)
        return np.array(keys), np.array([self.values[(s, label)] for s in keys], dtype=np.float64)


def _decode(word: str, real_bytes: int) -> float:
    if len(word) != 2 * real_bytes:
        raise ValueError(f"expected {2 * real_bytes} hex digits, got {word!r}")
    bits = np.array([int(word, 16)], dtype=np.uint32 if real_bytes == 4 else np.uint64)
    return float(bits.view(np.float32 if real_bytes == 4 else np.float64)[0])


def parse_driver_output(text: str, origin: str) -> DriverOutput:
    lines = text.splitlines()
    if not lines or not lines[0].startswith("fw "):
        first = lines[0] if lines else ""
        raise OutputError(f"{origin}: line 1: expected the 'fw ...' header, got {first!r}")
    fields, _, source = lines[0].partition(" source=")
    header = dict(item.partition("=")[::2] for item in fields.split()[1:])
    header["source"] = source
    for key in ("robot", "dof", "real_bytes", "fold", "steps"):
        if key not in header:
            raise OutputError(f"{origin}: line 1: header lacks {key}=")
    out = DriverOutput(origin=origin, header=header)
    real_bytes = out.real_bytes
    ended = False
    for lineno, line in enumerate(lines[1:], 2):
        parts = line.split()
        if not parts:
            continue
        try:
            if parts[0] == "r" and len(parts) == 3:
                out.regions.append((int(parts[1]), parts[2]))
            elif parts[0] == "o" and len(parts) >= 3:
                key = (int(parts[1]), parts[2])
                if key in out.values:
                    raise ValueError(f"second output for step {key[0]} {key[1]}")
                out.values[key] = np.array([_decode(w, real_bytes) for w in parts[3:]])
            elif parts[0] == "s" and len(parts) == 3:
                out.stack[parts[1]] = int(parts[2])
            elif parts[0] == "fw-end":
                ended = True
            else:
                raise ValueError(f"unknown line {line[:60]!r}")
        except ValueError as exc:
            raise OutputError(f"{origin}: line {lineno}: {exc}") from None
    if not ended:
        raise OutputError(f"{origin}: output ends before 'fw-end' after {len(lines)} lines (firmware stopped early?)")
    return out
