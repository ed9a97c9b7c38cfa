"""armgen: one console command for the toolchain, from any directory.

  armgen generate [--robot FILE] --out DIR    derive a robot and write its C, numpy, CasADi code
  armgen bindings --out DIR                    build the C library beside DIR's Python bindings
  armgen sim run SCENARIO --out DIR            simulate one scenario
  armgen sim report --out DIR                  every scenario of the report
  armgen firmware [...]                        the generated controller on an emulated Cortex-M4F
  armgen ident fit|excite|simulate [...]       identification from logs (python -m ident)
  armgen schema robot|scenario                 the robot or scenario file format

Each subcommand is the module of the same job (python -m derive, python -m
sim, ...) with the same options; `armgen <command> --help` lists them.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import re
import sys

from . import __version__
from .paths import resource

# subcommand -> (module whose main(argv) runs it, one line of help)
COMMANDS: dict[str, tuple[str | None, str]] = {
    "generate": ("derive.__main__", "derive a robot file and generate its code (python -m derive)"),
    "bindings": ("derive.bindings", "build the C library of generated Python bindings (python -m derive.bindings)"),
    "sim": ("sim.__main__", "simulate: `sim run SCENARIO --out DIR`, `sim report --out DIR` (python -m sim)"),
    "firmware": ("firmware.__main__", "build and check the generated controller on an emulated Cortex-M4F"),
    "ident": (
        "ident.cli",
        "identification: `ident fit --robot R --log CSV --out DIR`, `ident excite`, `ident simulate`",
    ),
    "schema": (None, "print the robot or scenario file format"),
}
SCHEMA_DOC = "docs/file_formats.md"
SCHEMAS = {"robot": "Robot files", "scenario": "Scenario files"}
SCHEMA_HINT = (
    f"Robot and scenario file formats: `armgen schema robot`, `armgen schema scenario` "
    f"({SCHEMA_DOC}); every input rule: docs/input_rules.md."
)


def schema_text(kind: str) -> str:
    """The section of docs/file_formats.md that describes one file kind."""
    text = resource(SCHEMA_DOC).read_text(encoding="utf-8")
    title = SCHEMAS[kind]
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    if m is None:
        raise LookupError(f"{SCHEMA_DOC}: no section '## {title}'")
    return f"{title}\n{'=' * len(title)}\n{m.group(1).strip()}\n"


def _schema(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="armgen schema", description="Print the format of a robot or scenario file.")
    ap.add_argument("kind", choices=sorted(SCHEMAS))
    args = ap.parse_args(argv)
    sys.stdout.write(schema_text(args.kind))
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(
        prog="armgen", description=__doc__, epilog=SCHEMA_HINT, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--version", action="version", version=f"armgen {__version__}")
    ap.add_argument("command", choices=list(COMMANDS), help="; ".join(f"{k}: {v[1]}" for k, v in COMMANDS.items()))
    ap.add_argument("args", nargs=argparse.REMAINDER, help="the command's own options (armgen COMMAND --help)")
    if not argv:
        ap.print_help()
        return 2
    args = ap.parse_args(argv[:1] if argv[0] not in ("-h", "--help", "--version") else argv)
    rest = argv[1:]
    if args.command == "schema":
        return _schema(rest)
    module = COMMANDS[args.command][0]
    assert module is not None
    main_of = importlib.import_module(module).main
    kwargs = {"prog": f"armgen {args.command}"} if "prog" in inspect.signature(main_of).parameters else {}
    return int(main_of(rest, **kwargs) or 0)


if __name__ == "__main__":
    sys.exit(main())
