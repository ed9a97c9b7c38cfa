"""Robot file: load and validate a planar serial arm description.

The file is YAML (schema in README.md). Values are kept exact: integers,
decimals and rational strings such as "1/3" become SymPy Rationals, so the
derivation can fold them without rounding. Every problem is reported as one
line ``FILE: FIELD: PROBLEM`` through :class:`RobotFileError`.
"""
from __future__ import annotations

import keyword
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import sympy as sp
import yaml

LINK_KEYS = ("length", "mass", "com", "inertia", "damping")
TOP_KEYS = ("name", "gravity", "links")
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary "
    "_Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local".split()
)
_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_NUMBER_STRING = re.compile(r"\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?(\s*/\s*\d+(\.\d*)?([eE][-+]?\d+)?)?\s*\Z")


class _DuplicateKey(Exception):
    def __init__(self, key, mark):
        self.key, self.mark = key, mark


def _construct_unique_mapping(loader, node, deep=False):
    """A mapping constructor that rejects a key given twice: plain YAML keeps
    the last value silently, which would hide an edit to the wrong line."""
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:           # unhashable key: SafeLoader reports it below
            continue
        if duplicate:
            raise _DuplicateKey(key, key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


class _UniqueKeyLoader(yaml.SafeLoader):
    pass


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping)


class RobotFileError(ValueError):
    """A robot file is malformed; the message is one line naming file and field."""

    def __init__(self, path, field: str, problem: str):
        self.path, self.field, self.problem = str(path), field, problem
        super().__init__(f"{path}: {field}: {problem}")


@dataclass(frozen=True)
class Link:
    length: sp.Rational
    mass: sp.Rational
    com: sp.Rational
    inertia: sp.Rational
    damping: sp.Rational


@dataclass(frozen=True)
class Robot:
    name: str
    gravity: sp.Rational
    links: tuple[Link, ...]
    source: str = "<memory>"

    @property
    def dof(self) -> int:
        return len(self.links)


def _exact(path, field: str, value) -> sp.Rational:
    """Turn a YAML scalar into an exact Rational, or raise naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise RobotFileError(path, field, f"expected a number, got {type(value).__name__} {value!r}")
    if isinstance(value, float):
        if not math.isfinite(value):
            raise RobotFileError(path, field, f"must be finite, got {value!r}")
        # repr() is the shortest decimal that round-trips, so 0.1 stays 1/10.
        return sp.Rational(Fraction(repr(value)))
    if isinstance(value, int):
        return sp.Integer(value)
    if not _NUMBER_STRING.match(value):
        raise RobotFileError(path, field, f"expected a number or a ratio such as \"1/3\", got {value!r}")
    num, _, den = value.partition("/")
    den_value = Fraction(den.strip()) if den else Fraction(1)
    if den_value == 0:
        raise RobotFileError(path, field, f"division by zero in {value!r}")
    return sp.Rational(Fraction(num.strip()) / den_value)


def _check_keys(path, where: str, mapping: dict, keys: tuple[str, ...]) -> None:
    for key in mapping:
        if key not in keys:
            raise RobotFileError(path, f"{where}{key}", f"unknown key (expected one of {', '.join(keys)})")
    for key in keys:
        if key not in mapping:
            raise RobotFileError(path, f"{where}{key}", "missing")


def parse_robot(data, path="<memory>") -> Robot:
    """Validate an already-parsed YAML document and build a Robot."""
    if data is None:
        raise RobotFileError(path, "<file>", "empty file")
    if not isinstance(data, dict):
        raise RobotFileError(path, "<file>", f"expected a mapping at top level, got {type(data).__name__}")
    _check_keys(path, "", data, TOP_KEYS)

    name = data["name"]
    if not isinstance(name, str) or not _C_IDENTIFIER.match(name):
        raise RobotFileError(path, "name", f"must be a valid C identifier, got {name!r}")
    if name.startswith("_"):
        # The name prefixes every generated C identifier and, upper-cased, every
        # macro; a leading underscore makes them reserved identifiers (C11 7.1.3).
        raise RobotFileError(path, "name", f"{name!r} starts with '_', which the generated C identifiers may not")
    if name in C_KEYWORDS:
        raise RobotFileError(path, "name", f"{name!r} is a C keyword")
    if keyword.iskeyword(name):
        raise RobotFileError(path, "name", f"{name!r} is a Python keyword (the name is also the generated module's)")

    gravity = _exact(path, "gravity", data["gravity"])
    if gravity < 0:
        raise RobotFileError(path, "gravity", f"must be >= 0 (it acts along -y), got {gravity}")

    links = data["links"]
    if not isinstance(links, list):
        raise RobotFileError(path, "links", f"expected a list of links, got {type(links).__name__}")
    if len(links) < 2:
        raise RobotFileError(path, "links", f"need at least 2 links, got {len(links)}")
    parsed = []
    for i, link in enumerate(links):
        where = f"links[{i}]"
        if not isinstance(link, dict):
            raise RobotFileError(path, where, f"expected a mapping, got {type(link).__name__}")
        _check_keys(path, where + ".", link, LINK_KEYS)
        v = {k: _exact(path, f"{where}.{k}", link[k]) for k in LINK_KEYS}
        if v["length"] <= 0:
            raise RobotFileError(path, f"{where}.length", f"must be > 0, got {v['length']}")
        if v["mass"] <= 0:
            raise RobotFileError(path, f"{where}.mass", f"must be > 0, got {v['mass']}")
        if v["inertia"] < 0:
            raise RobotFileError(path, f"{where}.inertia", f"must be >= 0, got {v['inertia']}")
        if not 0 <= v["com"] <= v["length"]:
            raise RobotFileError(path, f"{where}.com", f"must lie in [0, length={v['length']}], got {v['com']}")
        if v["damping"] < 0:
            raise RobotFileError(path, f"{where}.damping", f"must be >= 0, got {v['damping']}")
        parsed.append(Link(**v))
    return Robot(name=name, gravity=gravity, links=tuple(parsed), source=str(path))


def load_robot(path) -> Robot:
    """Read and validate a robot file. Raises RobotFileError with one line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RobotFileError(path, "<file>", f"cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise RobotFileError(path, "<file>", f"not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except _DuplicateKey as exc:
        raise RobotFileError(path, str(exc.key), f"duplicate key at line {exc.mark.line + 1}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise RobotFileError(path, "<file>", f"invalid YAML{where}: {problem}") from None
    return parse_robot(data, path)
