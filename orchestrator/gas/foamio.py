"""Reading the ASCII fields of OpenFOAM time directories (the case writes ascii)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..errors import ResultReadError

_INTERNAL = re.compile(r"^internalField\s+(uniform|nonuniform)\s*", re.M)
_LIST_HEAD = re.compile(r"List<(scalar|vector)>\s*(\d+)\s*\(")


def time_dirs(case_dir: Path) -> list[tuple[float, Path]]:
    """Numeric time directories of a case, sorted by time."""
    out = []
    for p in Path(case_dir).iterdir():
        if p.is_dir():
            try:
                out.append((float(p.name), p))
            except ValueError:
                continue
    return sorted(out)


def read_internal_field(path: Path, n_cells: int) -> np.ndarray:
    """internalField of a volScalarField (n,) or volVectorField (n, 3)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ResultReadError(f"{path}: cannot read OpenFOAM field: {exc}") from None
    m = _INTERNAL.search(text)
    if not m:
        raise ResultReadError(f"{path}: no internalField entry")
    rest = text[m.end():]
    if m.group(1) == "uniform":
        end = rest.index(";")
        vals = np.array(rest[:end].replace("(", " ").replace(")", " ").split(), dtype=float)
        if vals.size == 1:
            return np.full(n_cells, vals[0])
        if vals.size == 3:
            return np.tile(vals, (n_cells, 1))
        raise ResultReadError(f"{path}: cannot read uniform value {rest[:end]!r}")
    h = _LIST_HEAD.match(rest)
    if not h:
        raise ResultReadError(f"{path}: nonuniform internalField is not an ascii List<scalar|vector>")
    kind, n = h.group(1), int(h.group(2))
    if n != n_cells:
        raise ResultReadError(f"{path}: {n} values, expected {n_cells} cells")
    body_end = rest.index("\n)", h.end()) if "\n)" in rest[h.end():] else rest.rindex(")")
    body = rest[h.end():body_end]
    vals = np.array(body.replace("(", " ").replace(")", " ").split(), dtype=float)
    width = 3 if kind == "vector" else 1
    if vals.size != n * width:
        raise ResultReadError(f"{path}: {vals.size} numbers, expected {n * width}")
    if not np.isfinite(vals).all():
        raise ResultReadError(f"{path}: non-finite values in internalField")
    return vals.reshape(n, 3) if width == 3 else vals
