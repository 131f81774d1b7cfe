"""A scene written back as TOML, so that each sweep point's run can be reproduced from its file."""

from __future__ import annotations

import math
from typing import Any

from ..scene import Scene


def scene_toml(scene: Scene, header: str = "") -> str:
    """TOML text that loads back to ``scene`` (fields left at None are omitted)."""
    data = scene.model_dump(mode="json", exclude_none=True)
    lines = [f"# {ln}" for ln in header.splitlines()]
    _table(data, [], lines)
    return "\n".join(lines).strip() + "\n"


def _table(data: dict, path: list[str], lines: list[str]) -> None:
    scalars = {k: v for k, v in data.items() if not _is_table(v) and not _is_table_array(v)}
    if path and (scalars or not data):
        lines += ["", f"[{'.'.join(path)}]"]
    for k, v in scalars.items():
        lines.append(f"{k} = {_value(v)}")
    for k, v in data.items():
        if _is_table(v):
            _table(v, path + [k], lines)
        elif _is_table_array(v):
            for item in v:
                lines += ["", f"[[{'.'.join(path + [k])}]]"]
                for ik, iv in item.items():
                    lines.append(f"{ik} = {_value(iv)}")


def _is_table(v: Any) -> bool:
    return isinstance(v, dict)


def _is_table_array(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write {v} to TOML")
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise ValueError(f"cannot write {type(v).__name__} to TOML")
