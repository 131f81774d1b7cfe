"""The coupled worker's ranks: one process alone, or P processes under ``mpirun -np P``.

Rank 0 alone touches the exchange directory. What the ranks must agree on (the gas velocity,
whether to go on) comes from rank 0 by broadcast, so the ranks cannot diverge: each LIGGGHTS
command is collective and must be called by all of them. Each rank computes the exchange of
its own particles; per-cell sums are reduced over the ranks and the censuses gathered on rank 0.
"""

from __future__ import annotations

import ctypes
import time
from typing import Any, Optional

import numpy as np

from ...checks.census import ParticleCensus

DECIDE_POLL_S = 0.0005
"""How often a waiting rank looks for rank 0's decision."""


class SerialRanks:
    """One process: every collective is the identity."""

    size = 1
    rank = 0
    root = True

    def handle(self) -> Optional[ctypes.c_void_p]:
        """The MPI_Comm to open LIGGGHTS on (None: ``lammps_open_no_mpi``)."""
        return None

    def gather(self, value: Any) -> Optional[list]:
        """Every rank's ``value``, as a list on rank 0 (None elsewhere)."""
        return [value]

    def decide(self, code: int) -> int:
        """Rank 0's ``code`` on every rank; the others sleep while they wait (no busy MPI wait)."""
        return code

    def bcast_array(self, array: Optional[np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
        return array

    def gather_rows(self, ids: np.ndarray, rows: np.ndarray, n: int) -> Optional[np.ndarray]:
        """The (n, k) rows of all ranks in id order (ids 1..n) on rank 0, None elsewhere."""
        out = np.empty((n, rows.shape[1]))
        out[ids - 1] = rows
        return out

    def allreduce_sum(self, array: np.ndarray) -> np.ndarray:
        """The sum over the ranks of a per-cell array, on every rank."""
        return np.asarray(array, dtype=float)

    def all_true(self, flag: bool) -> bool:
        """True on every rank when ``flag`` is true on every rank."""
        return bool(flag)

    def bcast_object(self, value: Any) -> Any:
        """Rank 0's ``value`` (a small picklable object) on every rank."""
        return value

    def combine_census(self, census: ParticleCensus) -> ParticleCensus:
        """The census of all ranks' particles on rank 0 (this rank's own elsewhere)."""
        return census

    def abort(self, code: int) -> None:
        raise SystemExit(code)


class MpiRanks(SerialRanks):
    """MPI_COMM_WORLD through mpi4py (imported here: it initialises MPI and finalises it at exit)."""

    def __init__(self):
        from mpi4py import MPI

        self.MPI = MPI
        self.comm = MPI.COMM_WORLD
        self.size = self.comm.Get_size()
        self.rank = self.comm.Get_rank()
        self.root = self.rank == 0

    def handle(self) -> ctypes.c_void_p:
        # as LAMMPS' python module does: the address of mpi4py's MPI_Comm, read as a pointer
        return ctypes.c_void_p.from_address(self.MPI._addressof(self.comm))

    def gather(self, value: Any) -> Optional[list]:
        return self.comm.gather(value, root=0)

    def decide(self, code: int) -> int:
        # rank 0 may wait minutes for the coupler; a blocking MPI_Bcast would spin on every core
        buf = np.array([code if self.root else 0], dtype=np.int64)
        req = self.comm.Ibcast(buf, root=0)
        while not req.Test():
            time.sleep(DECIDE_POLL_S)
        return int(buf[0])

    def bcast_array(self, array: Optional[np.ndarray], shape: tuple[int, ...]) -> np.ndarray:
        buf = np.ascontiguousarray(array, dtype=float) if self.root else np.empty(shape)
        self.comm.Bcast(buf, root=0)
        return buf

    def gather_rows(self, ids: np.ndarray, rows: np.ndarray, n: int) -> Optional[np.ndarray]:
        k = rows.shape[1]
        counts = self.comm.gather(ids.size, root=0)
        local = np.ascontiguousarray(rows, dtype=float)
        local_ids = np.ascontiguousarray(ids, dtype=np.int64)
        if self.root:
            all_ids = np.empty(sum(counts), dtype=np.int64)
            all_rows = np.empty((sum(counts), k))
            self.comm.Gatherv(local_ids, (all_ids, counts), root=0)
            self.comm.Gatherv(local, (all_rows, [c * k for c in counts]), root=0)
            out = np.full((n, k), np.nan)
            out[all_ids - 1] = all_rows
            return out
        self.comm.Gatherv(local_ids, None, root=0)
        self.comm.Gatherv(local, None, root=0)
        return None

    def allreduce_sum(self, array: np.ndarray) -> np.ndarray:
        local = np.ascontiguousarray(array, dtype=float)
        out = np.empty_like(local)
        self.comm.Allreduce(local, out, op=self.MPI.SUM)
        return out

    def all_true(self, flag: bool) -> bool:
        return bool(self.comm.allreduce(int(bool(flag)), op=self.MPI.MIN))

    def bcast_object(self, value: Any) -> Any:
        return self.comm.bcast(value, root=0)

    def combine_census(self, census: ParticleCensus) -> ParticleCensus:
        parts = self.comm.gather(census, root=0)
        return ParticleCensus.combine(parts) if self.root else census

    def abort(self, code: int) -> None:
        self.comm.Abort(code)


def world(use_mpi: bool) -> SerialRanks:
    return MpiRanks() if use_mpi else SerialRanks()
