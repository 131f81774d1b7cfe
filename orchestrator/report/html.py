"""The report page ``report.html``, rendered from templates/report/ with StrictUndefined."""

from __future__ import annotations

import math
from pathlib import Path

import jinja2

from ..inputs.templating import templates_root


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_root() / "report")),
        undefined=jinja2.StrictUndefined,
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        keep_trailing_newline=True,
    )


def fmt(x, digits: int = 4) -> str:
    """A number for the page: NaN and None as 'n/a'."""
    if x is None:
        return "n/a"
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}"


def render_page(context: dict) -> str:
    env = environment()
    env.filters["num"] = fmt
    return env.get_template("report.html.j2").render(**context)


def write_page(path: Path, context: dict) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(render_page(context))
    tmp.replace(path)
