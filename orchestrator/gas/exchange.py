"""The gas exchange directory: the records between the coupler and sandFoam, and their bells.

Record kinds and columns of the gas side (docs/exchange-protocol.md); the record format is
``orchestrator.runtime.exchange.records``. ``prepare`` empties the directory, writes the coupler's pid
and makes the two doorbells: ``sandFoam.bell`` (the coupler rings it after ``to_gas.<n>`` or
``stop``) and ``coupler.bell`` (sandFoam rings it after ``mesh.bin`` and ``from_gas.<n>``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from ..runtime.exchange.directory import ExchangeDirectory
from ..runtime.exchange.records import KIND_FROM_GAS, KIND_MESH, KIND_TO_GAS, Record, read_record, write_record

FLAG_TURBULENT = 1

MESH_COLUMNS = ("Cx", "Cy", "Cz", "V")
TO_GAS_COLUMNS = ("alpha", "Ksl", "Sx", "Sy", "Sz")
FROM_GAS_COLUMNS = ("Ux", "Uy", "Uz", "p", "nuEff", "k", "epsilon")

MESH_FILE = "mesh.bin"
PID_FILE = "coupler.pid"
GAS_READER = "sandFoam"
COUPLER_READER = "coupler"


class Exchange(ExchangeDirectory):
    """The exchange directory of one gas solver, the coupler's side (one place per solver, not per rank)."""

    def __init__(self, directory: Path):
        super().__init__(directory, me=COUPLER_READER, peer=GAS_READER)

    def to_gas(self, step: int) -> Path:
        return self.record("to_gas", step)

    def from_gas(self, step: int) -> Path:
        return self.record("from_gas", step)

    @property
    def mesh_file(self) -> Path:
        return self.dir / MESH_FILE

    @property
    def pid_file(self) -> Path:
        return self.dir / PID_FILE

    def prepare(self, coupler_pid: Optional[int] = None, bells: Optional[bool] = None) -> None:
        """The directory empty of records, with the coupler's pid (sandFoam watches it) and,
        where the file system allows, the two doorbells."""
        super().prepare(bells)
        if coupler_pid is not None:
            self.write_atomic(PID_FILE, f"{coupler_pid}\n")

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
