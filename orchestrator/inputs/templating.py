"""Jinja environment for every generated input file.

``StrictUndefined`` makes a misspelt variable an error instead of an empty
string silently leaking into a solver deck.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import jinja2


def templates_root() -> Path:
    """The Jinja templates: ``templates/`` at the top of a source checkout, ``orchestrator/templates/``
    in an installed wheel (the build copies the one into the other, pyproject.toml)."""
    package = Path(__file__).resolve().parents[1]
    installed = package / "templates"
    return installed if installed.is_dir() else package.parent / "templates"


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
