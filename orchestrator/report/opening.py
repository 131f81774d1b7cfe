"""The report's opening: the run's last snapshot as ``sandstorm view`` draws it, and its movie.

The picture is written into the report directory as ``last_snapshot.png``. The movie is linked
where ``sandstorm view --movie`` left it (the report directory, else the run's ``view/``); without
one the page gives the command that makes it.
"""

from __future__ import annotations

import os
import shlex
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..rundir.layout import RunDir
from ..stats.rundata import RunData
from ..view.movie import FORMATS
from ..view.picture import write_picture

PICTURE = "last_snapshot.png"


@dataclass(frozen=True)
class Opening:
    """What the page shows and says at its top."""

    picture: str  # file name in the report directory
    time_s: float
    number: int  # which snapshot, from 1
    snapshots: int
    has_gas: bool
    movie: Optional[str]  # link relative to the report directory, None when there is no movie
    movie_command: str


def find_movie(run_dir: Path, report_dir: Path) -> Optional[Path]:
    """The run's movie: movie.mp4 or movie.gif in the report directory, else in the run's view/."""
    for folder in (Path(report_dir), RunDir(run_dir).view):
        for suffix in FORMATS:
            path = folder / f"movie{suffix}"
            if path.is_file():
                return path
    return None


def write_opening(run: RunData, out: Path) -> Opening:
    """Draw the last snapshot into ``out`` and find the movie; returns what the page says of them."""
    index = len(run.snapshots) - 1
    write_picture(run, index, Path(out) / PICTURE)
    movie = find_movie(run.run_dir, out)
    link = Path(os.path.relpath(movie, out)).as_posix() if movie is not None else None
    return Opening(PICTURE, run.snapshots[index].time_s, index + 1, len(run.snapshots), run.has_gas, link,
                   f"sandstorm view {shlex.quote(str(run.run_dir))} --movie")
