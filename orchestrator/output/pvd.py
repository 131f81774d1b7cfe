"""ParaView collection files (``.pvd``) that turn VTK files into a time series.

A collection row is one file at one time. Rows of the same time with different ``part``
numbers are read together, as the blocks of one data set named by each row's ``name``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence
from xml.sax.saxutils import quoteattr

from ..rundir.layout import write_atomic


def write_pvd(path: Path, entries: Sequence[tuple[float, str]]) -> None:
    """One series: ``entries`` are (simulated time in s, file path relative to the .pvd)."""
    write_collection(path, [(t, 0, "", rel) for t, rel in entries])


def write_collection(path: Path, rows: Sequence[tuple[float, int, str, str]]) -> None:
    """``rows`` are (simulated time in s, part, block name or "", file path relative to the .pvd)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for t, part, name, rel in rows:
        named = f" name={quoteattr(name)}" if name else ""
        lines.append(f'    <DataSet timestep="{t:.9g}" group="" part="{part}"{named} file={quoteattr(rel)}/>')
    lines += ["  </Collection>", "</VTKFile>", ""]
    write_atomic(Path(path), "\n".join(lines))
