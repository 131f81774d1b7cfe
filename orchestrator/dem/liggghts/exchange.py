"""The file exchange between the coupler and a DEM process, each fluid step.

Same record format as the gas exchange (``orchestrator.exchange.records``: 64-byte header
with magic, version, kind, step, shape; little-endian float64; written under a temporary
name and renamed). Per fluid step n:

- the DEM writes ``from_dem.<n>.bin``: (N, 7) rows id, x, y, z, vx, vy, vz, sorted by id
  (n = 0 is the initial state, written once the deck is set up);
- the coupler writes ``to_dem.<n>.bin``: (N, 3) force on each particle (same id order),
  held for the fluid step's DEM steps; the DEM then writes ``from_dem.<n>.bin``.

Each writer rings the reader's doorbell (``dem.bell``, ``coupler.bell``, made by the
coupler's ``prepare``; without them both sides poll), each reader waits on its own bell with
a bounded wait that also watches the peer's process; a ``stop`` file (rung like a record)
ends the DEM cleanly. Consumed files are deleted by the reader.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Literal, Optional

import numpy as np

from ...errors import ResultReadError
from ...exchange.doorbell import Doorbell, bell_path, bells_wanted, make_bells
from ...exchange.records import KIND_FROM_DEM, KIND_TO_DEM, STOP_FILE, read_record, step_file, write_record
from ...exchange.wait import wait_for_file

FROM_DEM_COLUMNS = ("id", "x", "y", "z", "vx", "vy", "vz")
DEM_READER = "dem"
COUPLER_READER = "coupler"


def restart_file_name(step: int | str) -> str:
    """The LIGGGHTS restart file written after ``step`` (in the run dir): the coupled worker's
    after a fluid step, a dry run's after a DEM step; ``"*"``: LIGGGHTS' own pattern."""
    return f"dem-{step}.restart"


class DemExchange:
    """The exchange directory between the coupler and one DEM process, seen from one side."""

    def __init__(self, directory: Path, side: Literal["coupler", "dem"] = "coupler"):
        self.dir = Path(directory)
        self.side = side
        self.inbox: Optional[Doorbell] = None
        self.outbox: Optional[Doorbell] = None

    def prepare(self, bells: Optional[bool] = None) -> None:
        """(The coupler, before starting the DEM.) Empty the directory and make the bells."""
        self.close()
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in self.dir.iterdir():
            if f.is_file() or f.is_fifo():
                f.unlink()
        if bells_wanted() if bells is None else bells:
            make_bells(self.dir, (DEM_READER, COUPLER_READER))
        self.open_bells()

    def open_bells(self) -> None:
        """Open this side's bells where the directory has them (else both sides poll)."""
        mine, theirs = (COUPLER_READER, DEM_READER) if self.side == "coupler" else (DEM_READER, COUPLER_READER)
        self.inbox = Doorbell.open(bell_path(self.dir, mine))
        self.outbox = Doorbell.open(bell_path(self.dir, theirs))

    def ring(self) -> None:
        if self.outbox is not None:
            self.outbox.ring()

    def to_dem(self, step: int) -> Path:
        return self.dir / step_file("to_dem", step)

    def from_dem(self, step: int) -> Path:
        return self.dir / step_file("from_dem", step)

    @property
    def stop_file(self) -> Path:
        return self.dir / STOP_FILE

    def write_state(self, step: int, ids: np.ndarray, x: np.ndarray, v: np.ndarray, time: float) -> None:
        data = np.empty((ids.shape[0], len(FROM_DEM_COLUMNS)))
        data[:, 0] = ids
        data[:, 1:4] = x
        data[:, 4:7] = v
        write_record(self.from_dem(step), KIND_FROM_DEM, step, data, time=time)
        self.ring()

    def read_state(self, step: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        rec = read_record(self.from_dem(step), kind=KIND_FROM_DEM, step=step, nrows=n, ncols=len(FROM_DEM_COLUMNS))
        self.from_dem(step).unlink()
        ids = rec.data[:, 0].astype(np.int64)
        if np.any(np.diff(ids) <= 0):
            raise ResultReadError(f"{rec.path}: particle ids are not sorted and unique")
        return ids, rec.data[:, 1:4], rec.data[:, 4:7], rec.time

    def write_forces(self, step: int, force: np.ndarray, time: float) -> None:
        write_record(self.to_dem(step), KIND_TO_DEM, step, np.asarray(force, float), time=time)
        self.ring()

    def read_forces(self, step: int, n: int) -> np.ndarray:
        rec = read_record(self.to_dem(step), kind=KIND_TO_DEM, step=step, nrows=n, ncols=3)
        self.to_dem(step).unlink()
        return rec.data

    def request_stop(self) -> None:
        tmp = self.dir / ".stop.tmp"
        tmp.write_text("stop\n")
        os.replace(tmp, self.stop_file)
        self.ring()

    def wait(self, path: Path, timeout_s: float, alive: Optional[Callable[[], bool]] = None) -> str:
        return wait_for_file(path, timeout_s, alive, bell=self.inbox)

    def close(self) -> None:
        for bell in (self.inbox, self.outbox):
            if bell is not None:
                bell.close()
        self.inbox = self.outbox = None
