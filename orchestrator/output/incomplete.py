"""Snapshots a solver was still writing when it died, moved out of the series.

LIGGGHTS writes ``post/particles_<step>.vtp`` (and its bounding box, and the contact
dump) in place; a solver killed in the middle of a write leaves a truncated file that
ParaView and the statistics cannot read. After a run ends abnormally the run directory
is tidied: every such file goes to ``post/incomplete/`` (kept for inspection, out of the
time series) and the caller names it in its error and in ``failure.txt``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from ..errors import ResultReadError
from ..rundir.layout import RunDir
from .contacts import contact_files, read_contacts

_VTK_XML = re.compile(r"^(particles|particles_boundingBox)_\d+\.(vtp|vtr)$")
_VTK_END = b"</VTKFile>"


def vtk_xml_complete(path: Path) -> bool:
    """A VTK XML file is whole when it ends with its closing tag (the writer puts it last)."""
    try:
        with open(path, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - 64))
            return fh.read().rstrip().endswith(_VTK_END)
    except OSError:
        return False


def contact_dump_complete(path: Path) -> bool:
    """A local dump is whole when the contact reader accepts it (rows match the header)."""
    try:
        read_contacts(path)
    except ResultReadError:
        return False
    return True


def set_aside_incomplete(run_dir: Path) -> list[str]:
    """Move every truncated snapshot to ``post/incomplete/``; return their new relative paths.

    Only the newest contact dump is checked line by line: the solver writes them in step
    order, so an earlier one was closed before the next began.
    """
    rd = RunDir(run_dir)
    post, aside = rd.post, rd.incomplete
    if not post.is_dir():
        return []
    bad = [name for name in sorted(os.listdir(post)) if _VTK_XML.match(name) and not vtk_xml_complete(post / name)]
    contacts = contact_files(run_dir)
    if contacts and not contact_dump_complete(contacts[-1][1]):
        bad.append(contacts[-1][1].name)
    if bad:
        aside.mkdir(exist_ok=True)
    for name in bad:
        os.replace(post / name, aside / name)
    return [(aside / name).relative_to(rd.path).as_posix() for name in bad]


def aside_note(moved: list[str]) -> str:
    """One sentence for an error message or ``failure.txt`` (empty when nothing was moved)."""
    if not moved:
        return ""
    return f"set aside {len(moved)} snapshot(s) the solver did not finish writing: {', '.join(moved)}"
