"""ParaView collection files (``.pvd``) that turn a VTK series into a time series."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence
from xml.sax.saxutils import quoteattr

from ..rundir import write_atomic


def write_pvd(path: Path, entries: Sequence[tuple[float, str]]) -> None:
    """``entries`` are (simulated time in s, file path relative to the .pvd)."""
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    lines += [
        f'    <DataSet timestep="{t:.9g}" group="" part="0" file={quoteattr(rel)}/>' for t, rel in entries
    ]
    lines += ["  </Collection>", "</VTKFile>", ""]
    write_atomic(Path(path), "\n".join(lines))
