"""An OpenFOAM case directory as an object: its time directories, processor directories and fields.

One reader of the gas's files for everyone who needs them, apart from the process that runs
sandFoam: the gas solver (reading results, merging a parallel run's processors), the statistics
and ``view`` (the fields at a time), and the checkpoints (the time directory of a checkpoint,
reconstructed from the processors when the gas ran on several ranks; the time directories after
it removed on a restart).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import RestartError, ResultReadError
from .decomposition import processor_dirs, reconstruct
from .foamio import read_internal_field, time_dirs

TIME_TOLERANCE = 1e-9
"""Relative tolerance of a time directory's name against a time (names carry rounded digits)."""


@dataclass(frozen=True)
class FoamCase:
    path: Path

    @property
    def processors(self) -> list[Path]:
        """processor0, processor1 ... of a decomposed case, in rank order."""
        return processor_dirs(self.path)

    def times(self, with_field: Optional[str] = None) -> list[tuple[float, Path]]:
        """(time, directory) of the serial time directories, by time; only those holding
        ``with_field`` when given. Empty when the case does not exist."""
        if not self.path.is_dir():
            return []
        found = time_dirs(self.path)
        return [(t, p) for t, p in found if (p / with_field).is_file()] if with_field else found

    def at(self, time_s: float, folder: Optional[Path] = None) -> Optional[Path]:
        """The time directory (of the case, or of one of its processors) at ``time_s`` holding U."""
        for t, d in time_dirs(folder or self.path):
            if abs(t - time_s) <= TIME_TOLERANCE * max(1.0, time_s) and (d / "U").is_file():
                return d
        return None

    def field(self, time_dir: Path, name: str, n_cells: Optional[int] = None) -> np.ndarray:
        """The internal field ``name`` of a time directory: (n,) or (n, 3)."""
        return read_internal_field(Path(time_dir) / name, n_cells)

    def field_at(self, time_s: float, name: str, n_cells: Optional[int] = None) -> np.ndarray:
        d = self.at(time_s)
        if d is None:
            raise ResultReadError(f"{self.path}: no time directory at t = {time_s:g} s")
        return self.field(d, name, n_cells)

    def reconstruct(self, profile, up_to: Optional[str] = None) -> None:
        """The processors' time directories (up to ``up_to``) merged into serial ones."""
        reconstruct(profile, self.path, up_to)

    def written_time(self, time_s: float, profile_factory) -> str:
        """The name of the serial time directory at ``time_s``, reconstructed from the processors
        first when needed (``profile_factory()`` gives the OpenFOAM profile for that);
        RestartError when the gas did not write it."""
        d = self.at(time_s)
        if d is None:
            procs = self.processors
            written = self.at(time_s, procs[0]) if procs else None
            if written is not None:
                self.reconstruct(profile_factory(), up_to=written.name)
                d = self.at(time_s)
        if d is None:
            raise RestartError(f"{self.path}: no time directory at t = {time_s:g} s for the checkpoint")
        return d.name

    def prune_after(self, time_s: float) -> list[Path]:
        """Remove the time directories (serial and per processor) after ``time_s``; returns them."""
        removed = []
        if not self.path.is_dir():
            return removed
        limit = time_s * (1 + TIME_TOLERANCE) + 1e-12
        for folder in [self.path, *self.processors]:
            for t, d in time_dirs(folder):
                if t > limit:
                    shutil.rmtree(d)
                    removed.append(d)
        return removed
