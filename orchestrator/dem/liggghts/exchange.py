"""The file exchange between the coupler and a DEM process, each fluid step.

Same record format as the gas exchange (``orchestrator.runtime.exchange.records``: 64-byte header
with magic, version, kind, step, shape; little-endian float64; written under a temporary
name and renamed). The DEM process computes the particles' half of the exchange itself
(``orchestrator.coupling.particle_side``), so every record is per cell. Per fluid step n:

- the coupler writes ``to_dem.<n>.bin``: (cells, 3) the gas velocity after gas step n (the
  one the particles feel; n = first step: the gas's initial state);
- the DEM answers with ``from_dem.<n>.bin``: (cells + CENSUS_ROWS, 8): per cell the solid
  volume (m^3; the gas fraction follows from it exactly as the DEM bounded it), Ksl, Sx, Sy, Sz
  (the feed of gas step n + 1) and Fx, Fy, Fz (the drag the particles received in step n, summed
  per cell), then CENSUS_ROWS rows holding, flattened, the particle census
  (``orchestrator.coupling.census``) of the state after step n.

``worker.json`` (written by the coupler before the DEM starts) holds the resolved scene and the
watchdog's speed bound. Each writer rings the reader's doorbell (``dem.bell``,
``coupler.bell``, made by the coupler's ``prepare``; without them both sides poll), each
reader waits on its own bell with a bounded wait that also watches the peer's process; a
``stop`` file (rung like a record) ends the DEM cleanly. Consumed files are deleted by the reader.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Callable, Literal, Optional

import numpy as np

from ...coupling.census import WIDTH as CENSUS_WIDTH
from ...coupling.census import ParticleCensus
from ...coupling.particle_side import CellFeed, StepReply
from ...runtime.exchange.doorbell import Doorbell, bell_path, bells_wanted, make_bells
from ...runtime.exchange.records import KIND_FROM_DEM, KIND_TO_DEM, STOP_FILE, read_record, step_file, write_record
from ...runtime.exchange.wait import wait_for_file

FROM_DEM_COLUMNS = ("solid_volume", "Ksl", "Sx", "Sy", "Sz", "Fx", "Fy", "Fz")
CENSUS_ROWS = math.ceil(CENSUS_WIDTH / len(FROM_DEM_COLUMNS))
SETUP_FILE = "worker.json"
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

    def write_setup(self, setup: dict) -> None:
        (self.dir / SETUP_FILE).write_text(json.dumps(setup))

    def read_setup(self) -> dict:
        return json.loads((self.dir / SETUP_FILE).read_text())

    def write_gas(self, step: int, u_cells: np.ndarray, time: float) -> None:
        write_record(self.to_dem(step), KIND_TO_DEM, step, np.asarray(u_cells, float), time=time)
        self.ring()

    def read_gas(self, step: int, cells: int) -> np.ndarray:
        rec = read_record(self.to_dem(step), kind=KIND_TO_DEM, step=step, nrows=cells, ncols=3)
        self.to_dem(step).unlink()
        return rec.data

    def write_reply(self, reply: StepReply, time: float) -> None:
        f = reply.feed
        cells = f.alpha.shape[0]
        width = len(FROM_DEM_COLUMNS)
        data = np.zeros((cells + CENSUS_ROWS, width))
        data[:cells, 0] = f.solid_volume
        data[:cells, 1] = f.ksl
        data[:cells, 2:5] = f.source
        data[:cells, 5:8] = reply.force_cells
        tail = reply.census.to_row()
        data[cells:].flat[:tail.size] = tail
        write_record(self.from_dem(reply.step), KIND_FROM_DEM, reply.step, data, time=time)
        self.ring()

    def read_reply(self, step: int, volumes: np.ndarray, alpha_min: float) -> StepReply:
        """The DEM's answer to fluid step ``step`` on a mesh of cells of ``volumes``."""
        cells = volumes.shape[0]
        rec = read_record(self.from_dem(step), kind=KIND_FROM_DEM, step=step, nrows=cells + CENSUS_ROWS,
                          ncols=len(FROM_DEM_COLUMNS))
        self.from_dem(step).unlink()
        d = rec.data
        tail = d[cells:].ravel()
        feed = CellFeed.from_solid(d[:cells, 0].copy(), volumes, alpha_min, d[:cells, 1].copy(), d[:cells, 2:5].copy())
        return StepReply(step, feed, d[:cells, 5:8].copy(), ParticleCensus.from_row(tail))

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
