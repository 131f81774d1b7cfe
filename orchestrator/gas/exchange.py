"""The gas exchange directory: the records between the coupler and sandFoam, and their bells.

Record kinds and columns of the gas side (docs/exchange-protocol.md); the record format is
``orchestrator.runtime.exchange.records``. ``prepare`` empties the directory, writes the coupler's pid
and makes the two doorbells: ``sandFoam.bell`` (the coupler rings it after ``to_gas.<n>`` or
``stop``) and ``coupler.bell`` (sandFoam rings it after ``mesh.bin`` and ``from_gas.<n>``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import numpy as np

from ..runtime.exchange.doorbell import BELL_SUFFIX, Doorbell, bell_path, bells_wanted, make_bells
from ..runtime.exchange.records import KIND_FROM_GAS, KIND_MESH, KIND_TO_GAS, STOP_FILE, Record, read_record, step_file, write_record

FLAG_TURBULENT = 1

MESH_COLUMNS = ("Cx", "Cy", "Cz", "V")
TO_GAS_COLUMNS = ("alpha", "Ksl", "Sx", "Sy", "Sz")
FROM_GAS_COLUMNS = ("Ux", "Uy", "Uz", "p", "nuEff", "k", "epsilon")

MESH_FILE = "mesh.bin"
PID_FILE = "coupler.pid"
GAS_READER = "sandFoam"
COUPLER_READER = "coupler"


class Exchange:
    """The exchange directory of one gas solver (one place per solver, not per rank)."""

    def __init__(self, directory: Path):
        self.dir = Path(directory)
        self.inbox: Optional[Doorbell] = None
        """the coupler's bell, rung by sandFoam (None: poll the directory)"""
        self.outbox: Optional[Doorbell] = None
        """sandFoam's bell, rung by the coupler"""

    def to_gas(self, step: int) -> Path:
        return self.dir / step_file("to_gas", step)

    def from_gas(self, step: int) -> Path:
        return self.dir / step_file("from_gas", step)

    @property
    def mesh_file(self) -> Path:
        return self.dir / MESH_FILE

    @property
    def stop_file(self) -> Path:
        return self.dir / STOP_FILE

    @property
    def pid_file(self) -> Path:
        return self.dir / PID_FILE

    def prepare(self, coupler_pid: Optional[int] = None, bells: Optional[bool] = None) -> None:
        """Create the directory empty of records (stale files would confuse a new run), with
        the coupler's pid and, where the file system allows, the two doorbells."""
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in self.dir.iterdir():
            if f.is_file() and (f.suffix in (".bin", ".tmp") or f.name in (STOP_FILE, PID_FILE)):
                f.unlink()
            elif f.name.endswith(BELL_SUFFIX):
                f.unlink()
        if coupler_pid is not None:
            tmp = self.dir / ("." + PID_FILE + ".tmp")
            tmp.write_text(f"{coupler_pid}\n")
            os.replace(tmp, self.pid_file)
        self.close()
        if (bells_wanted() if bells is None else bells) and make_bells(self.dir, (GAS_READER, COUPLER_READER)):
            self.inbox = Doorbell(bell_path(self.dir, COUPLER_READER))
            self.outbox = Doorbell(bell_path(self.dir, GAS_READER))

    def ring(self) -> None:
        if self.outbox is not None:
            self.outbox.ring()

    def write_to_gas(
        self, step: int, alpha: np.ndarray, ksl: np.ndarray, source: np.ndarray, *, time: float
    ) -> None:
        """The coupler's record for fluid step ``step``: alpha, Ksl (1/s), explicit source (m/s2)."""
        alpha = np.asarray(alpha, dtype=float)
        n = alpha.shape[0]
        data = np.empty((n, len(TO_GAS_COLUMNS)))
        data[:, 0] = alpha
        data[:, 1] = ksl
        data[:, 2:5] = np.broadcast_to(np.asarray(source, dtype=float), (n, 3))
        write_record(self.to_gas(step), KIND_TO_GAS, step, data, time=time)
        self.ring()

    def read_from_gas(self, step: int, nrows: int) -> Record:
        return read_record(
            self.from_gas(step), kind=KIND_FROM_GAS, step=step, nrows=nrows, ncols=len(FROM_GAS_COLUMNS)
        )

    def read_mesh(self) -> Record:
        return read_record(self.mesh_file, kind=KIND_MESH, ncols=len(MESH_COLUMNS))

    def request_stop(self) -> None:
        tmp = self.dir / ("." + STOP_FILE + ".tmp")
        tmp.write_text("stop\n")
        os.replace(tmp, self.stop_file)
        self.ring()

    def close(self) -> None:
        for bell in (self.inbox, self.outbox):
            if bell is not None:
                bell.close()
        self.inbox = self.outbox = None
