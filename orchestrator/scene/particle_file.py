"""``particles.file``: the grains' initial states as a CSV next to the scene.

A scene with thousands of given grains is short when they live in a file: one header line
``x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s``, then one row per particle
with all nine numbers (position, velocity, angular velocity). The format is strict so that a
file means one thing: no comments, no blank lines, no missing columns, finite numbers only.
Written with ``repr`` of each float, a file reads back bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import SceneError

COLUMNS = ("x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "wx_rad_s", "wy_rad_s", "wz_rad_s")
HEADER = ",".join(COLUMNS)


def read_particle_file(path: str | Path, count: int, source: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities and angular velocities ((count, 3) arrays) of the file's rows;
    a SceneError for ``source`` names ``particles.file``, the line and what is allowed."""
    where = f"particles.file = {str(path)!r}"
    lines = _lines(path, where, source)
    if not lines or lines[0].strip() != HEADER:
        first = lines[0] if lines else ""
        raise SceneError(source, [f"{where}: line 1 is {first!r}; the header must be {HEADER!r}"])
    rows = [_row(line, n, where, source) for n, line in enumerate(lines[1:], start=2)]
    if len(rows) != count:
        raise SceneError(source, [f"{where} holds {len(rows)} row{'s' if len(rows) != 1 else ''} but"
                                  f" particles.count = {count}; allowed: one row per particle"])
    values = np.array(rows, dtype=float).reshape(count, len(COLUMNS))
    return values[:, 0:3].copy(), values[:, 3:6].copy(), values[:, 6:9].copy()


def particle_file_text(position_m, velocity_m_s, angular_velocity_rad_s) -> str:
    """The CSV of these (N, 3) arrays, each float as its ``repr``: it reads back exactly."""
    values = np.hstack([np.asarray(a, dtype=float).reshape(-1, 3)
                        for a in (position_m, velocity_m_s, angular_velocity_rad_s)])
    rows = (",".join(repr(float(v)) for v in row) for row in values)
    return "\n".join([HEADER, *rows]) + "\n"


def write_particle_file(path: str | Path, position_m, velocity_m_s, angular_velocity_rad_s) -> None:
    """Write :func:`particle_file_text` to ``path``."""
    Path(path).write_text(particle_file_text(position_m, velocity_m_s, angular_velocity_rad_s), encoding="utf-8")


def _lines(path: str | Path, where: str, source: str | Path) -> list[str]:
    try:
        return Path(path).read_text(encoding="utf-8-sig").splitlines()
    except FileNotFoundError:
        raise SceneError(source, [f"{where}: no such file (a CSV of the grains; a relative path is read"
                                  " from the scene file's directory)"]) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(source, [f"{where}: cannot read the file: {exc}"]) from None


def _row(line: str, n: int, where: str, source: str | Path) -> list[float]:
    cells = line.split(",")
    if len(cells) != len(COLUMNS):
        raise SceneError(source, [f"{where}: line {n} has {len(cells)} column{'s' if len(cells) != 1 else ''};"
                                  f" allowed: {len(COLUMNS)} ({HEADER})"])
    return [_number(cell, name, n, where, source) for cell, name in zip(cells, COLUMNS)]


def _number(cell: str, name: str, n: int, where: str, source: str | Path) -> float:
    try:
        v = float(cell)
    except ValueError:
        raise SceneError(source, [f"{where}: line {n} {name} = {cell!r} is not a number"]) from None
    if not math.isfinite(v):
        raise SceneError(source, [f"{where}: line {n} {name} = {cell.strip()} is not finite; allowed: a finite number"])
    return v
