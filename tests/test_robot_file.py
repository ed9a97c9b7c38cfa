"""The robot file: exact values in, every malformed file out with one line
naming the file, the field and the problem, and nothing written."""

from __future__ import annotations

import subprocess
import sys

import pytest
import sympy as sp
from derive_helpers import ARM3, ARM4, ROOT, model

from derive import RobotFileError, derive_model, load_robot

LINK = "{length: 0.5, mass: 2, com: 0.25, inertia: 0.04, damping: 0.5}"
VALID = f"name: arm2\ngravity: 9.81\nlinks:\n  - {LINK}\n  - {LINK}\n"


def _link(**override) -> str:
    fields = dict(length="0.5", mass="2", com="0.25", inertia="0.04", damping="0.5")
    fields.update(override)
    return "{" + ", ".join(f"{k}: {v}" for k, v in fields.items() if v is not None) + "}"


def _file(name="arm2", gravity="9.81", links=None, extra="") -> str:
    links = [_link(), _link()] if links is None else links
    body = "".join(f"  - {link}\n" for link in links)
    return f"name: {name}\ngravity: {gravity}\nlinks:\n{body}{extra}"


# (case id, file content as bytes or str, field named in the message, words of the problem)
MALFORMED = [
    ("empty file", "", "<file>", "empty"),
    ("only comments", "# nothing here\n", "<file>", "empty"),
    ("invalid YAML", "name: [arm2\ngravity: 9.81\n", "<file>", "invalid YAML"),
    ("top level is a list", "- name: arm2\n", "<file>", "mapping"),
    ("missing top key", VALID.replace("gravity: 9.81\n", ""), "gravity", "missing"),
    ("unknown top key", VALID + "colour: red\n", "colour", "unknown key"),
    ("duplicate key", VALID + "name: arm9\n", "name", "duplicate key"),
    ("not UTF-8", b"name: arm\xe9\ngravity: 9.81\n", "<file>", "UTF-8"),
    ("missing link key", _file(links=[_link(), _link(inertia=None)]), "links[1].inertia", "missing"),
    ("unknown link key", _file(links=[_link(radius="0.1"), _link()]), "links[0].radius", "unknown key"),
    ("length is a list", _file(links=[_link(length="[1, 2]"), _link()]), "links[0].length", "expected a number"),
    ("mass is a boolean", _file(links=[_link(mass="true"), _link()]), "links[0].mass", "expected a number"),
    ("length is text", _file(links=[_link(length="long"), _link()]), "links[0].length", "expected a number"),
    ("ratio divides by zero", _file(links=[_link(), _link(com='"1/0"')]), "links[1].com", "division by zero"),
    ("zero length", _file(links=[_link(length="0"), _link()]), "links[0].length", "> 0"),
    ("negative mass", _file(links=[_link(), _link(mass="-1")]), "links[1].mass", "> 0"),
    ("negative inertia", _file(links=[_link(inertia="-0.01"), _link()]), "links[0].inertia", ">= 0"),
    ("negative damping", _file(links=[_link(damping="-0.1"), _link()]), "links[0].damping", ">= 0"),
    ("com beyond the link", _file(links=[_link(com="0.6"), _link()]), "links[0].com", "[0, length"),
    ("com before the joint", _file(links=[_link(), _link(com="-0.1")]), "links[1].com", "[0, length"),
    ("NaN mass", _file(links=[_link(mass=".nan"), _link()]), "links[0].mass", "finite"),
    ("infinite length", _file(links=[_link(), _link(length=".inf")]), "links[1].length", "finite"),
    ("NaN gravity", _file(gravity=".nan"), "gravity", "finite"),
    ("negative gravity", _file(gravity="-9.81"), "gravity", ">= 0"),
    ("name starts with a digit", _file(name="3arm"), "name", "C identifier"),
    ("name with a dash", _file(name="arm-3"), "name", "C identifier"),
    ("name is a number", _file(name="42"), "name", "C identifier"),
    ("name is a C keyword", _file(name="double"), "name", "C keyword"),
    ("name starts with an underscore", _file(name="_arm"), "name", "starts with '_'"),
    ("name is a Python keyword", _file(name="lambda"), "name", "Python keyword"),
    ("one link", _file(links=[_link()]), "links", "at least 2"),
    ("links is a mapping", "name: arm2\ngravity: 9.81\nlinks: {length: 1}\n", "links", "list"),
    ("a link is a number", _file(links=[_link(), "3"]), "links[1]", "mapping"),
]


@pytest.mark.parametrize("content, field, problem", [c[1:] for c in MALFORMED], ids=[c[0] for c in MALFORMED])
def test_malformed_robot_file_is_rejected_with_one_line_naming_file_field_problem(tmp_path, content, field, problem):
    path = tmp_path / "robot.yaml"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    message = str(info.value)
    assert "\n" not in message, f"message spans lines: {message!r}"
    assert message.startswith(f"{path}: {field}: "), f"expected '{path}: {field}: ...', got {message!r}"
    assert problem in message, f"expected the problem to mention {problem!r}, got {message!r}"


def test_unreadable_robot_file_is_rejected_naming_the_file(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(RobotFileError, match=r"absent\.yaml: <file>: cannot read"):
        load_robot(path)


def test_cli_on_malformed_file_prints_one_error_line_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(_file(links=[_link(mass="-1"), _link()]))
    before = sorted(p.name for p in tmp_path.rglob("*"))
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, "-m", "derive", "--robot", str(bad), "--out", str(out)],
        cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2, f"exit code {run.returncode}, stderr {run.stderr!r}"
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0] == f"error: {bad}: links[0].mass: must be > 0, got -1", (
        f"stderr was {run.stderr!r}"
    )
    assert run.stdout == "", f"nothing should be printed on stdout, got {run.stdout!r}"
    assert not out.exists() and sorted(p.name for p in tmp_path.rglob("*")) == before, "the failed run wrote files"


def test_report_arm_file_holds_exact_spec_values():
    r = load_robot(ARM3)
    assert r.name == "arm3" and r.dof == 3
    assert r.gravity == sp.Rational(981, 100), f"gravity {r.gravity!r}"
    for i, link in enumerate(r.links):
        got = (link.length, link.mass, link.com, link.inertia)
        want = (sp.Rational(1, 3), sp.Integer(3), sp.Rational(1, 6), sp.Rational(1, 36))
        assert got == want, f"links[{i}] (length, mass, com, inertia): expected {want}, got {got}"
        # SPEC: a uniform rod, I = m l^2 / 12 exactly.
        assert link.inertia == link.mass * link.length**2 / 12


@pytest.mark.parametrize(
    "text, value",
    [
        ('"1/3"', sp.Rational(1, 3)),
        ("0.1", sp.Rational(1, 10)),
        ("3", sp.Integer(3)),
        ('"2.5/5"', sp.Rational(1, 2)),
        ('"1e-1"', sp.Rational(1, 10)),
        ('" 2 / 8 "', sp.Rational(1, 4)),
    ],
)
def test_numbers_in_robot_file_become_exact_rationals(tmp_path, text, value):
    path = tmp_path / "robot.yaml"
    path.write_text(_file(links=[_link(length=text, com="0"), _link()]))
    got = load_robot(path).links[0].length
    assert isinstance(got, sp.Rational) and got == value, f"{text} became {got!r}, expected {value}"


def test_two_link_file_loads_and_derives(tmp_path):
    path = tmp_path / "arm2.yaml"
    path.write_text(VALID)
    r = load_robot(path)
    m = model(r.dof)
    values = m.params.values(r)
    mass = m.numeric("mass_matrix", values)
    assert mass.shape == (2, 2) and mass.free_symbols <= set(m.state.q), (
        f"M of arm2 has free symbols {mass.free_symbols - set(m.state.q)}"
    )


def test_four_link_unequal_arm_file_loads():
    r = load_robot(ARM4)
    assert r.dof == 4 and len({link.length for link in r.links}) == 4 and len({link.mass for link in r.links}) == 4


def test_parameter_values_reject_a_robot_with_another_link_count():
    with pytest.raises(ValueError, match="has 4 links"):
        derive_model(3).params.values(load_robot(ARM4))
