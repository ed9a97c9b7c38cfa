"""Read a GNU ld map file (-Wl,-Map): which input section of which object or
library member ended up where, and how big it is.

Used for the size figures (the generated code versus the runtime library it
pulls in) and for the address ranges of the runtime library, whose executed
instructions the counting plugin reports separately.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

_INPUT = re.compile(r"^ (\S+)\s+0x([0-9a-fA-F]+)\s+0x([0-9a-fA-F]+)\s+(\S.*)$")
_NAME_ONLY = re.compile(r"^ (\S+)$")
_CONTINUED = re.compile(r"^\s+0x([0-9a-fA-F]+)\s+0x([0-9a-fA-F]+)\s+(\S.*)$")
_OUTPUT = re.compile(r"^(\.\S+|/DISCARD/)\b")
_MEMBER = re.compile(r"(lib[^/()]*\.a)\(([^)]+)\)$")

# Output sections by the column arm-none-eabi-size (Berkeley format) counts them in.
TEXT_OUTPUTS = (".text", ".ARM.extab", ".ARM.exidx", ".init_array")
DATA_OUTPUTS = (".data",)
BSS_OUTPUTS = (".bss",)


class LinkMapError(ValueError):
    """A map file that cannot be read; one line naming the file."""


@dataclass(frozen=True)
class InputSection:
    output: str  # output section it was placed in (.text, .data, .bss, ...)
    name: str  # input section name (.text.arm3_fk, .rodata, COMMON, ...)
    address: int
    size: int
    origin: str  # object path or "libm.a(member.o)"

    @property
    def library(self) -> str | None:
        """The archive (libm.a, libc_nano.a, ...) for a library member, else None."""
        m = _MEMBER.search(self.origin)
        return m.group(1) if m else None

    @property
    def member(self) -> str:
        m = _MEMBER.search(self.origin)
        return f"{m.group(1)}({m.group(2)})" if m else self.origin

    @property
    def column(self) -> str | None:
        """'text', 'data' or 'bss' as arm-none-eabi-size counts it; None if not loaded."""
        if self.output in TEXT_OUTPUTS:
            return "text"
        if self.output in DATA_OUTPUTS:
            return "data"
        if self.output in BSS_OUTPUTS:
            return "bss"
        return None


def read_link_map(path: Path) -> list[InputSection]:
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise LinkMapError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        start = lines.index("Linker script and memory map") + 1
    except ValueError:
        raise LinkMapError(f"{path}: not a GNU ld map file (no 'Linker script and memory map')") from None
    sections: list[InputSection] = []
    output = None
    pending = None
    for line in lines[start:]:
        m = _OUTPUT.match(line)
        if m:
            output, pending = m.group(1), None
            continue
        if output is None:
            continue
        if pending is not None:
            c = _CONTINUED.match(line)
            if c:
                sections.append(
                    InputSection(output, pending, int(c.group(1), 16), int(c.group(2), 16), c.group(3).strip())
                )
            pending = None
            continue
        m = _INPUT.match(line)
        if m and not m.group(1).startswith("*"):
            sections.append(
                InputSection(output, m.group(1), int(m.group(2), 16), int(m.group(3), 16), m.group(4).strip())
            )
            continue
        m = _NAME_ONLY.match(line)
        if m and not m.group(1).startswith("*"):
            pending = m.group(1)
    return [s for s in sections if s.size > 0]


def runtime_text_ranges(sections: list[InputSection]) -> list[tuple[int, int]]:
    """Merged [lo, hi) address ranges of library code (libm, libc, libgcc, ...) in .text."""
    spans = sorted(
        (s.address, s.address + s.size)
        for s in sections
        if s.library is not None and s.output == ".text" and s.name.startswith(".text")
    )
    merged: list[tuple[int, int]] = []
    for lo, hi in spans:
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(hi, merged[-1][1]))
        else:
            merged.append((lo, hi))
    return merged
