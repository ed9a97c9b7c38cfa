"""Jinja2 environments over the repository's templates/ folder: the one way text files are written from templates.

Code templates (C, Python) render printed strings verbatim; HTML templates
(``autoescape=True``) escape every value that is not marked safe.
Undefined variables are errors in both.
"""

from __future__ import annotations

from pathlib import Path

import jinja2

from .paths import resource

TEMPLATE_ROOT = resource("templates")


def environment(root: Path = TEMPLATE_ROOT, autoescape: bool = False) -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(root)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=autoescape,
    )


def render(template: str, autoescape: bool = False, **context) -> str:
    """templates/<template> rendered with context."""
    return environment(autoescape=autoescape).get_template(template).render(**context)


__all__ = ["TEMPLATE_ROOT", "environment", "render"]
