"""Jinja environment for every generated input file.

``StrictUndefined`` makes a misspelt variable an error instead of an empty
string silently leaking into a solver deck.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import jinja2


def templates_root() -> Path:
    """``orchestrator/templates/``: the package ``orchestrator.templates``, the same in a checkout and an install."""
    return Path(__file__).resolve().parent / "templates"


@lru_cache(maxsize=None)
def environment(subdir: str) -> jinja2.Environment:
    """The environment loading ``templates/<subdir>/``."""
    root = templates_root() / subdir
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(root)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=False,
        autoescape=False,
    )


def render(subdir: str, template: str, **context) -> str:
    return environment(subdir).get_template(template).render(**context)
