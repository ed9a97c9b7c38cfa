"""Robot file: load and validate a planar serial arm description.

The file is YAML (schema in README.md), read by the shared loader
armgen.yaml_input (size, nesting and alias limits, duplicate keys, YAML 1.2
numbers). Values are kept exact: integers, decimals (from the text as
written, so 0.1 is 1/10 and a 20-digit decimal is not rounded through a
double) and rational strings such as "1/3" become SymPy Rationals, so the
derivation can fold them without rounding. Every rule is listed in
docs/input_rules.md; every problem is one line ``FILE: FIELD: PROBLEM``
through :class:`RobotFileError`.
"""

from __future__ import annotations

import keyword
import re
import sys
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import sympy as sp

from armgen.yaml_input import InputFileError, Real, field_name, kind, load_yaml, short_repr

LINK_KEYS = ("length", "mass", "com", "inertia", "damping")
TOP_KEYS = ("name", "gravity", "links")
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto if "
    "inline int long register restrict return short signed sizeof static struct switch typedef "
    "union unsigned void volatile while _Bool _Complex _Imaginary "
    "_Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local".split()
)
MAX_NAME = 64
# The generated Python modules are <name>, <name>_c and <name>_casadi; none may shadow
# a module the generated code imports (templates/python, templates/casadi), a package
# the project depends on (pyproject.toml), a standard-library module, or this project's own.
GENERATED_MODULE_SUFFIXES = ("", "_c", "_casadi")
IMPORTED_MODULES = frozenset({"numpy", "casadi", "cffi", "pycparser"})
DEPENDENCY_MODULES = frozenset(
    {"sympy", "scipy", "matplotlib", "jinja2", "yaml", "mpmath", "pytest", "hypothesis", "pinocchio", "mujoco"}
)
PROJECT_PACKAGES = frozenset({"derive", "sim", "firmware", "armgen", "tests", "benchmarks", "generated"})
# Every non-zero value's magnitude lies in [1e-9, 1e9]: then it, and any product of up
# to four values (m l^2 g, m l1 l2 ...: 1e-36 .. 1e36), is a normal number in float
# (FLT_MIN 1.2e-38, FLT_MAX 3.4e38) as well as in double. docs/input_rules.md says
# what this does not cover (the float build's forward dynamics squares M's entries).
MAGNITUDE = (Fraction(1, 10**9), Fraction(10**9))
MAX_DIGITS = 1000  # significant digits of one decimal (exact, but bounded work)
_C_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_DECIMAL = re.compile(r"\s*([-+]?)(\d*)(?:\.(\d*))?(?:[eE]([-+]?\d+))?\s*\Z", re.ASCII)
_RATIO = re.compile(r"\s*([^/]*?)\s*/\s*([^/]*?)\s*\Z")


class RobotFileError(InputFileError):
    """A robot file is malformed; the message is one line naming file and field."""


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


def _decimal(path, field: str, text: str, shown: str) -> Fraction:
    """The exact value of a decimal text such as "-1.25e-3", with bounded work."""
    m = _DECIMAL.match(text)
    if not m or not (m.group(2) or m.group(3)):
        raise RobotFileError(path, field, f'expected a number or a ratio such as "1/3", got {shown}')
    sign, whole, frac, exp = m.group(1), m.group(2), m.group(3) or "", m.group(4) or "0"
    digits = (whole + frac).lstrip("0")
    if not digits:
        return Fraction(0)
    if len(digits) > MAX_DIGITS:
        raise RobotFileError(path, field, f"{shown} has {len(digits)} significant digits; at most {MAX_DIGITS}")
    # About 10^order; |exponent| of 7 digits or more is never converted (it is far beyond every range).
    order = (
        (10**7 if not exp.startswith("-") else -(10**7))
        if len(exp.lstrip("+-")) > 6
        else int(exp) - len(frac) + len(digits) - 1
    )
    if order > 400 or order < -400:  # beyond double's range either way: no need to hold it exactly
        value = Fraction(10**401) if order > 0 else Fraction(1, 10**401)
    else:
        value = Fraction(int(digits)) * Fraction(10) ** (int(exp) - len(frac))
    return -value if sign == "-" else value


def exact_decimal(
    path, field: str, text: str, *, error: type[InputFileError] = RobotFileError, bounded: bool = True
) -> Fraction:
    """The exact value of one decimal text ("-1.25e-3"; no ratio, inf or nan), with at most MAX_DIGITS
    significant digits, refused in one line through `error` (another file kind's InputFileError subclass):
    the one decimal parser. `bounded` applies robot files' magnitude rule (every non-zero value in
    [1e-9, 1e9]); without it a non-zero magnitude need only lie in [1e-300, 1e300] (well inside double)."""
    shown = short_repr(text)
    m = _DECIMAL.match(text)
    if not m or not (m.group(2) or m.group(3)):
        raise error(path, field, f"expected a decimal number (SI units, no unit suffix), got {shown}")
    try:
        value = _decimal(path, field, text, shown)
        if bounded:
            _check_magnitude(path, field, value, shown)
    except RobotFileError as exc:
        if error is RobotFileError:
            raise
        raise error(path, field, exc.problem) from None
    if not bounded and value != 0 and not Fraction(1, 10**300) <= abs(value) <= 10**300:
        raise error(path, field, f"{shown}: a non-zero value must have a magnitude in [1e-300, 1e300] (double's range)")
    return value


def _exact(path, field: str, value) -> Fraction:
    """Turn a YAML value into an exact Fraction in range, or raise naming the field."""
    shown = short_repr(value)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise RobotFileError(path, field, f"expected a number, got {kind(value)} {shown}")
    if isinstance(value, Real):  # read from a file: exact from the text as written
        if value.text.lstrip("+-").lower() in (".inf", ".nan"):
            raise RobotFileError(path, field, f"must be finite, got {shown}")
        exact = _decimal(path, field, value.text, shown)
    elif isinstance(value, float):  # given from Python: its shortest round-tripping decimal
        if value != value or value in (float("inf"), float("-inf")):
            raise RobotFileError(path, field, f"must be finite, got {shown}")
        exact = Fraction(repr(value))
    elif isinstance(value, int):
        exact = Fraction(value)
    elif (ratio := _RATIO.match(value)) is not None:
        num = _decimal(path, field, ratio.group(1), shown)
        den = _decimal(path, field, ratio.group(2), shown)
        if den == 0:
            raise RobotFileError(path, field, f"division by zero in {shown}")
        exact = num / den
    else:
        exact = _decimal(path, field, value, shown)
    _check_magnitude(path, field, exact, shown)
    return exact


def _check_magnitude(path, field: str, value: Fraction, shown: str) -> None:
    """Non-zero values lie in [1e-9, 1e9]: finite and normal in double and in float, with room for products."""
    size = abs(value)
    if size == 0 or MAGNITUDE[0] <= size <= MAGNITUDE[1]:
        return
    if size > 10**308:
        why = "it is not finite in double or float (it overflows to inf)"
    elif size < Fraction(1, 10**308):
        why = "it underflows to 0 in double and float, against the field's rule"
    elif size > Fraction(34, 10) * 10**38:
        why = "it overflows the float build (FLT_MAX 3.4e38)"
    elif size < Fraction(12, 10) * Fraction(1, 10**38):
        why = "it is not a normal float (FLT_MIN 1.2e-38)"
    else:
        why = "out of range"
    raise RobotFileError(
        path,
        field,
        f"{shown}: {why}; a non-zero value must have a magnitude in [1e-9, 1e9], so "
        "that it and products of up to four values (m l^2 g) stay normal numbers in "
        "the float build (FLT_MIN 1.2e-38, FLT_MAX 3.4e38)",
    )


def _check_keys(path, where: str, mapping: dict, keys: tuple[str, ...]) -> None:
    for key in mapping:
        if key not in keys:
            raise RobotFileError(path, f"{where}{field_name(key)}", f"unknown key (expected one of {', '.join(keys)})")
    for key in keys:
        if key not in mapping:
            raise RobotFileError(path, f"{where}{key}", "missing")


def _check_name(path, name) -> str:
    if not isinstance(name, str):
        raise RobotFileError(path, "name", f"must be a valid C identifier, got {kind(name)} {short_repr(name)}")
    if len(name) > MAX_NAME:
        raise RobotFileError(
            path,
            "name",
            f"{short_repr(name)} is longer than {MAX_NAME} characters (it prefixes "
            "every generated C identifier and names the generated modules)",
        )
    if not _C_IDENTIFIER.match(name):
        raise RobotFileError(path, "name", f"must be a valid C identifier, got {short_repr(name)}")
    if name.startswith("_"):
        # The name prefixes every generated C identifier and, upper-cased, every
        # macro; a leading underscore makes them reserved identifiers (C11 7.1.3).
        raise RobotFileError(path, "name", f"{name!r} starts with '_', which the generated C identifiers may not")
    if name in C_KEYWORDS:
        raise RobotFileError(path, "name", f"{name!r} is a C keyword")
    if keyword.iskeyword(name):
        raise RobotFileError(path, "name", f"{name!r} is a Python keyword (the name is also the generated module's)")
    for module in (name + suffix for suffix in GENERATED_MODULE_SUFFIXES):
        owner = (
            "a standard-library module"
            if module in sys.stdlib_module_names
            else "a module the generated code imports"
            if module in IMPORTED_MODULES
            else "a package this project depends on"
            if module in DEPENDENCY_MODULES
            else "one of this project's packages"
            if module in PROJECT_PACKAGES
            else None
        )
        if owner:
            raise RobotFileError(
                path, "name", f"the generated module {module!r} would shadow {module!r}, {owner}; choose another name"
            )
    return name


def _singular_link(path, i: int, n: int) -> None:
    """A link whose com is on its joint and whose inertia is 0 gives joint i+1 none of its own mass to move."""
    what = (
        f"links[{i}]",
        f"com 0 and inertia 0 put all of link {i + 1}'s mass on joint {i + 1}'s axis with no "
        f"rotational inertia, so a torque at joint {i + 1} moves none of this link's mass",
    )
    if i == n - 1:
        raise RobotFileError(
            path,
            what[0],
            what[1] + ": the last row of M(q) is zero and M(q) is singular at "
            "every configuration (give com > 0 or inertia > 0)",
        )
    raise RobotFileError(
        path,
        what[0],
        what[1] + ": M(q) is then invertible only through the links beyond it and "
        "is singular where they cannot make up for it (e.g. point-mass "
        "links with the arm stretched); give com > 0 or inertia > 0",
    )


def parse_robot(data, path="<memory>") -> Robot:
    """Validate an already-parsed YAML document and build a Robot."""
    if data is None:
        raise RobotFileError(path, "<file>", "empty file")
    if not isinstance(data, dict):
        raise RobotFileError(path, "<file>", f"expected a mapping at top level, got {kind(data)}")
    _check_keys(path, "", data, TOP_KEYS)
    name = _check_name(path, data["name"])

    gravity = _exact(path, "gravity", data["gravity"])
    if gravity < 0:
        raise RobotFileError(path, "gravity", f"must be >= 0 (it acts along -y), got {short_repr(data['gravity'])}")

    links = data["links"]
    if not isinstance(links, list):
        raise RobotFileError(path, "links", f"expected a list of links, got {kind(links)}")
    if len(links) < 2:
        raise RobotFileError(path, "links", f"need at least 2 links, got {len(links)}")
    parsed = []
    for i, link in enumerate(links):
        where = f"links[{i}]"
        if not isinstance(link, dict):
            raise RobotFileError(path, where, f"expected a mapping, got {kind(link)}")
        _check_keys(path, where + ".", link, LINK_KEYS)
        v = {k: _exact(path, f"{where}.{k}", link[k]) for k in LINK_KEYS}
        got = {k: short_repr(link[k]) for k in LINK_KEYS}
        if v["length"] <= 0:
            raise RobotFileError(path, f"{where}.length", f"must be > 0, got {got['length']}")
        if v["mass"] <= 0:
            raise RobotFileError(path, f"{where}.mass", f"must be > 0, got {got['mass']}")
        if v["inertia"] < 0:
            raise RobotFileError(path, f"{where}.inertia", f"must be >= 0, got {got['inertia']}")
        if not 0 <= v["com"] <= v["length"]:
            raise RobotFileError(path, f"{where}.com", f"must lie in [0, length={got['length']}], got {got['com']}")
        if v["damping"] < 0:
            raise RobotFileError(path, f"{where}.damping", f"must be >= 0, got {got['damping']}")
        if v["com"] == 0 and v["inertia"] == 0:
            _singular_link(path, i, len(links))
        parsed.append(Link(**{k: sp.Rational(x.numerator, x.denominator) for k, x in v.items()}))
    return Robot(
        name=name, gravity=sp.Rational(gravity.numerator, gravity.denominator), links=tuple(parsed), source=str(path)
    )


def load_robot(path) -> Robot:
    """Read and validate a robot file. Raises RobotFileError with one line."""
    return parse_robot(load_yaml(path, RobotFileError), Path(path))
