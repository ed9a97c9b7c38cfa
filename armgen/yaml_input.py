"""The one YAML loader of robot and scenario files: bounded, strict, one line per problem.

A file is checked before it is parsed (a regular file, at most MAX_BYTES,
UTF-8, no control characters) and its document is built here from PyYAML's
event stream, not by PyYAML's recursive composer, so that every limit holds
before anything large exists:

- nesting deeper than MAX_DEPTH and documents that expand (through aliases,
  e.g. the 492-byte "billion laughs") to more than MAX_NODES nodes are
  refused as the events arrive;
- a key given twice in a mapping is refused (plain YAML keeps the last);
- scalars follow the YAML 1.2 core schema, so numbers are what people write:
  ``1e-3``, ``5e4``, ``-.5``, ``1E+3`` are numbers (PyYAML's YAML 1.1 reads
  the first two as text); ``yes``/``on`` are text, ``010`` is ten, no
  sexagesimal, hex or ``_`` digit groups, no timestamps, no merge keys, and
  no tags beyond str, int, float, bool, null, map and seq;
- a non-integer number is a :class:`Real`, a float that keeps the text it was
  written as, so robot files can take decimals exactly and messages can
  show what the user wrote.

Every problem is raised as ``error(path, field, problem)``; the error
classes of both file kinds derive from :class:`InputFileError`, which keeps
the message on one line. Values printed in messages go through
:func:`short_repr`, so no value is ever printed whole.
"""

from __future__ import annotations

import math
import os
import re
import stat
import sys
from pathlib import Path

import yaml

MAX_BYTES = 1 << 20  # 1 MiB; the shipped robot and scenario files are under 3 KiB
MAX_NODES = 10_000  # expanded nodes; the largest shipped file has about 60
MAX_DEPTH = 32  # nesting; the deepest shipped field (a full gain matrix) is 3 levels down
MAX_INT_DIGITS = 4300  # CPython's int/str conversion limit (sys.int_info.default_max_str_digits)
SHORT = 60  # characters of a value shown in a message

_TAG = "tag:yaml.org,2002:"
_NULL = re.compile(r"(~|null|Null|NULL|)\Z")
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_INT = re.compile(r"[-+]?[0-9]+\Z")
_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?\Z")
_SPECIAL_FLOAT = {
    ".inf": math.inf,
    ".Inf": math.inf,
    ".INF": math.inf,
    ".nan": math.nan,
    ".NaN": math.nan,
    ".NAN": math.nan,
}
# What PyYAML's reader refuses (yaml/reader.py NON_PRINTABLE), found here first for a clearer line.
_NON_TEXT = re.compile("[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_PLAIN_FIELD = re.compile(rf"[A-Za-z0-9_.\[\]-]{{1,{SHORT}}}\Z")
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


class Real(float):
    """A number read from a file, as a float, with the text it was written as
    (``text``): exact decimals for robot files, the user's own digits in messages."""

    __slots__ = ("text",)
    text: str

    def __new__(cls, value, text: str | None = None):
        self = super().__new__(cls, value)
        self.text = repr(float(value)) if text is None else text
        return self

    def __getnewargs__(self):
        return float(self), self.text


class InputFileError(ValueError):
    """A malformed input file: one line ``FILE: FIELD: PROBLEM``, whatever the
    path or problem hold (control characters escaped, long paths shortened)."""

    def __init__(self, path, field: str, problem: str):
        field = one_line(field)
        field = field if len(field) <= 120 else f"{field[:50]}...{field[-60:]}"
        self.path, self.field, self.problem = str(path), field, one_line(problem)
        super().__init__(f"{display_path(path)}: {self.field}: {self.problem}")


def one_line(text: str) -> str:
    """text with every control character escaped: a message never spans lines."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def display_path(path) -> str:
    """The path as printed first in a message: escaped, and at most 300 characters."""
    text = one_line(str(path))
    return text if len(text) <= 300 else f"{text[:120]}...{text[-170:]}"


def short_repr(value, limit: int = SHORT) -> str:
    """repr(value) cut to about `limit` characters, saying how long it was; never
    builds the repr of a large container or integer whole."""
    if isinstance(value, Real):
        text = value.text
    elif isinstance(value, bool) or value is None:
        return repr(value)
    elif isinstance(value, int):
        if value.bit_length() > 3.33 * MAX_INT_DIGITS:  # str() would refuse it: say how large it is
            return f"{'-' if value < 0 else ''}an integer of about {int(value.bit_length() * 0.30103)} digits"
        text = str(value)
        if len(text) > limit:
            return f"{text[:limit]}... ({len(text.lstrip('-'))} digits)"
    elif isinstance(value, str):
        if len(value) <= limit:
            return repr(value)
        return f"{value[:limit]!r}... ({len(value)} characters)"
    elif isinstance(value, (list, tuple, dict, set, frozenset)):
        text = _bounded_repr(value, limit)
    else:
        text = repr(value)
    text = one_line(text)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def _bounded_repr(value, limit: int) -> str:
    """repr of a container, built only until it is longer than `limit`."""
    parts, size = [], 0
    if isinstance(value, dict):
        items = (f"{short_repr(k, limit)}: {short_repr(v, limit)}" for k, v in value.items())
        open_, close = "{", "}"
    else:
        items = (short_repr(v, limit) for v in value)
        open_, close = ("[", "]") if isinstance(value, list) else ("(", ")") if isinstance(value, tuple) else ("{", "}")
    for item in items:
        parts.append(item)
        size += len(item) + 2
        if size > limit:
            parts.append("...")
            break
    return open_ + ", ".join(parts) + close


def field_name(key) -> str:
    """A mapping key as it appears in a FIELD: plain keys as they are, anything else short_repr'd."""
    if isinstance(key, str) and _PLAIN_FIELD.match(key):
        return key
    return short_repr(key, 40)


def kind(value) -> str:
    """The type of a value in the words of a message."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    names: dict[type, str] = {str: "text", list: "a list", dict: "a mapping"}
    return names.get(type(value), type(value).__name__)


class FieldReader:
    """Typed access to one parsed YAML document's fields; every refusal is one line FILE: FIELD: PROBLEM
    through `error` (the file kind's InputFileError subclass). The checks every file kind shares live
    here; a file kind's reader adds its own (mappings, vectors, gains)."""

    error: type[InputFileError] = InputFileError

    def __init__(self, path):
        self.path = path

    def fail(self, where: str, problem: str):
        raise self.error(self.path, where, problem)

    def number(self, where: str, value, *, minimum=None, positive=False, maximum=None, why="") -> float:
        """A finite double; `why` explains the bounds in the message."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number, got {kind(value)} {short_repr(value)}")
        # An int beyond the double range (10**400) would raise OverflowError in float().
        if isinstance(value, int) and abs(value) > sys.float_info.max:
            self.fail(where, f"must be finite in double, got {short_repr(value)}")
        x = float(value)
        if not math.isfinite(x):
            self.fail(where, f"must be finite, got {short_repr(value)}")
        if positive and x <= 0:
            self.fail(where, f"must be > 0, got {short_repr(value)}")
        if minimum is not None and x < minimum:
            self.fail(where, f"must be >= {minimum:g}{why}, got {short_repr(value)}")
        if maximum is not None and x > maximum:
            self.fail(where, f"must be <= {maximum:g}{why}, got {short_repr(value)}")
        return x


def real_value(text: str) -> float:
    """The double a number's text rounds to (inf for a text beyond the range, never an error)."""
    if text.lstrip("+-") in _SPECIAL_FLOAT:
        special = _SPECIAL_FLOAT[text.lstrip("+-")]
        return -special if text.startswith("-") else special
    return float(text)


# --- reading -------------------------------------------------------------------


def read_text(path, error) -> str:
    """The file's text, or error(path, "<file>", problem) in one line."""
    try:
        info = os.stat(path)
    except (OSError, ValueError) as exc:
        raise error(path, "<file>", f"cannot read: {_os_reason(exc)}") from None
    if stat.S_ISDIR(info.st_mode):
        raise error(path, "<file>", "is a directory, not a file")
    if not stat.S_ISREG(info.st_mode):
        # Reading a FIFO or a device could block forever or never end.
        raise error(path, "<file>", "not a regular file (a device, FIFO or socket)")
    if info.st_size > MAX_BYTES:
        raise error(path, "<file>", f"{info.st_size} bytes is larger than the limit of {MAX_BYTES} (1 MiB)")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_BYTES + 1)
    except OSError as exc:
        raise error(path, "<file>", f"cannot read: {_os_reason(exc)}") from None
    if len(data) > MAX_BYTES:
        raise error(path, "<file>", f"larger than the limit of {MAX_BYTES} bytes (1 MiB)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, column = _line_column(data[: exc.start].decode("utf-8", "replace"))
        raise error(
            path,
            "<file>",
            f"not UTF-8 text: byte 0x{data[exc.start]:02x} at line {line}, column {column} ({exc.reason})",
        ) from None
    bad = _NON_TEXT.search(text)
    if bad:
        line, column = _line_column(text[: bad.start()])
        raise error(
            path,
            "<file>",
            f"not a text file: control character U+{ord(bad.group()):04X} at line {line}, column {column}",
        )
    return text


def _os_reason(exc) -> str:
    if isinstance(exc, OSError):
        return exc.strerror or type(exc).__name__
    return str(exc)  # ValueError: e.g. an embedded null byte


def _line_column(before: str) -> tuple[int, int]:
    line = before.count("\n") + 1
    return line, len(before) - (before.rfind("\n") + 1) + 1


def load_yaml(path, error):
    """Read, check and parse one YAML file; the document's data (None when empty).

    error(path, field, problem) builds the exception raised for every problem.
    """
    path = Path(path)
    text = read_text(path, error)
    try:
        return _Builder(path, error).build(yaml.parse(text, Loader=yaml.SafeLoader))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(path, "<file>", f"invalid YAML{where}: {short_repr_text(problem, 120)}") from None


def _tag_name(tag: str) -> str:
    return short_repr_text("!!" + tag[len(_TAG) :] if tag.startswith(_TAG) else tag, 40)


def short_repr_text(text: str, limit: int) -> str:
    text = one_line(text)
    return text if len(text) <= limit else text[:limit] + "..."


# --- building the document from events ----------------------------------------


class _Open:
    """A mapping or sequence being built, with what is needed to name its fields."""

    __slots__ = ("value", "field", "anchor", "start_count", "key", "has_key")

    def __init__(self, value, field, anchor, start_count):
        self.value, self.field, self.anchor, self.start_count = value, field, anchor, start_count
        self.key, self.has_key = None, False


class _Builder:
    """The document from PyYAML's events, counting expanded nodes (an alias adds its
    anchor's size) and depth as they arrive; errors name the node's field."""

    def __init__(self, path, error):
        self.path, self.error = path, error
        self.anchors: dict[str, tuple[object, int]] = {}
        self.open_anchors: set[str] = set()
        self.stack: list[_Open] = []
        self.count = 0
        self.documents = 0
        self.result = None

    def fail(self, field, problem, mark=None):
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        raise self.error(self.path, field or "<file>", problem + where)

    # The field a new node gets: its parent's field plus its key or index.
    def _child_field(self) -> str:
        if not self.stack:
            return "<file>"
        top = self.stack[-1]
        if isinstance(top.value, list):
            return f"{top.field}[{len(top.value)}]" if top.field != "<file>" else f"[{len(top.value)}]"
        if not top.has_key:  # the node is a key: name the mapping
            return top.field
        key = field_name(top.key)
        return key if top.field == "<file>" else f"{top.field}.{key}"

    def _grow(self, size: int, event):
        self.count += size
        if self.count > MAX_NODES:
            self.fail(
                self._child_field(),
                f"the document expands to more than {MAX_NODES} nodes (through aliases, "
                "e.g. a 'billion laughs' bomb); robot and scenario files hold a few dozen",
                event.start_mark,
            )

    def _add(self, value, event):
        """Place a finished node into its parent (or as the document)."""
        if not self.stack:
            self.result = value
            return
        top = self.stack[-1]
        if isinstance(top.value, list):
            top.value.append(value)
        elif not top.has_key:
            if isinstance(value, (list, dict)):
                self.fail(top.field, f"a mapping key must be a single value, got {kind(value)}", event.start_mark)
            if value in top.value:
                field = field_name(value) if top.field == "<file>" else f"{top.field}.{field_name(value)}"
                self.fail(field, "duplicate key (a key may be given once in a mapping)", event.start_mark)
            top.key, top.has_key = value, True
        else:
            top.value[top.key] = value
            top.key, top.has_key = None, False

    def build(self, events):
        for event in events:
            if isinstance(event, yaml.DocumentStartEvent):
                self.documents += 1
                if self.documents > 1:
                    self.fail("<file>", "holds more than one YAML document", event.start_mark)
            elif isinstance(event, yaml.ScalarEvent):
                self._grow(1, event)
                value = self._scalar(event)
                if event.anchor is not None:
                    self.anchors[event.anchor] = (value, 1)
                self._add(value, event)
            elif isinstance(event, yaml.AliasEvent):
                if event.anchor in self.open_anchors:
                    self.fail(
                        self._child_field(),
                        f"alias *{short_repr_text(event.anchor, 40)} refers to a node "
                        "that contains it (a recursive structure)",
                        event.start_mark,
                    )
                if event.anchor not in self.anchors:
                    self.fail(
                        self._child_field(),
                        f"alias *{short_repr_text(event.anchor, 40)} has no anchor defined before it",
                        event.start_mark,
                    )
                value, size = self.anchors[event.anchor]
                self._grow(size, event)
                self._add(value, event)
            elif isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                mapping = isinstance(event, yaml.MappingStartEvent)
                self._check_tag(event, _TAG + ("map" if mapping else "seq"))
                if len(self.stack) >= MAX_DEPTH:
                    self.fail(self._child_field(), f"nested deeper than {MAX_DEPTH} levels", event.start_mark)
                if self.stack and isinstance(self.stack[-1].value, dict) and not self.stack[-1].has_key:
                    self.fail(
                        self.stack[-1].field,
                        "a mapping key must be a single value, got " + ("a mapping" if mapping else "a list"),
                        event.start_mark,
                    )
                self._grow(1, event)
                node = _Open({} if mapping else [], self._child_field(), event.anchor, self.count)
                if event.anchor is not None:
                    self.open_anchors.add(event.anchor)
                self.stack.append(node)
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                node = self.stack.pop()
                size = self.count - node.start_count + 1
                if node.anchor is not None:
                    self.open_anchors.discard(node.anchor)
                    self.anchors[node.anchor] = (node.value, size)
                self._add(node.value, event)
        return self.result

    def _check_tag(self, event, allowed: str):
        if event.tag not in (None, "!", allowed):
            self.fail(
                self._child_field(),
                f"tag {_tag_name(event.tag)} is not supported (plain values, lists and mappings only)",
                event.start_mark,
            )

    def _scalar(self, event):
        text, tag = event.value, event.tag
        if tag is None and event.implicit[0]:  # plain scalar: resolve by the YAML 1.2 core schema
            if _NULL.match(text):
                return None
            if text in _BOOL:
                return _BOOL[text]
            tag = _TAG + (
                "int"
                if _INT.match(text)
                else "float"
                if _FLOAT.match(text) or text.lstrip("+-") in _SPECIAL_FLOAT
                else "str"
            )
        elif tag in (None, "!"):  # quoted, or the non-specific tag: text
            return text
        if tag == _TAG + "str":
            return text
        if tag == _TAG + "int" and _INT.match(text):
            digits = len(text.lstrip("+-"))
            # Beyond CPython's conversion limit int() refuses; such a value is out of every range anyway.
            return int(text) if digits <= MAX_INT_DIGITS else Real(real_value(text), text)
        if tag == _TAG + "float" and (_FLOAT.match(text) or text.lstrip("+-") in _SPECIAL_FLOAT):
            return Real(real_value(text), text)
        if tag == _TAG + "bool" and text in _BOOL:
            return _BOOL[text]
        if tag == _TAG + "null" and _NULL.match(text):
            return None
        if tag in (_TAG + "int", _TAG + "float", _TAG + "bool", _TAG + "null"):
            self.fail(self._child_field(), f"{short_repr(text)} is not a valid {tag[len(_TAG) :]}", event.start_mark)
        self.fail(
            self._child_field(),
            f"tag {_tag_name(tag)} is not supported (plain values, lists and mappings only)",
            event.start_mark,
        )


__all__ = [
    "InputFileError",
    "MAX_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "Real",
    "display_path",
    "field_name",
    "kind",
    "load_yaml",
    "one_line",
    "real_value",
    "read_text",
    "short_repr",
]
