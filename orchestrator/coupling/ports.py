"""The coupler's two ports: exactly what its loop calls on the particle side and on the gas side.

The loop (``orchestrator.coupling.coupler``) deals in cells only. A :class:`ParticlePort` takes the
gas velocity of each fluid step and answers with a :class:`~orchestrator.coupling.particle_side.StepReply`
(the next feed, the drag it gave per cell, the particles' census); LIGGGHTS' peer does the
per-particle work in its worker, :class:`~orchestrator.coupling.local.LocalParticles` does it in this
process for a DEM that hands its particles over (the reference DEM). A :class:`GasPort` takes the
feed and answers with the new gas state (sandFoam's client, ``orchestrator.gas.solver.GasSolver``).
The run (``orchestrator.run.coupled``) builds both and hands them to the loop.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Protocol

import numpy as np

from .particle_side import StepReply


class GasStep(Protocol):
    """The gas state of one fluid step as the loop reads it (the watchdog reads the rest)."""

    U: np.ndarray
    """(cells, 3) gas velocity, m/s"""


class ParticlePort(Protocol):
    """The particle side of a coupled run, one fluid step at a time."""

    name: str
    label: str
    """how messages name the DEM"""
    timing: dict
    """seconds spent writing, waiting and reading exchanges (``write_s``, ``wait_s``, ``read_s``)"""

    @property
    def log_file(self) -> Path: ...

    @property
    def pid(self) -> Optional[int]:
        """The DEM's process id; None when it runs in the coupler's process."""

    def write_input(self) -> None: ...

    def start(self, u_cells: np.ndarray, *, speed_bound_m_s: float, first_step: int = 0,
              last_step: Optional[int] = None, checkpoint_every: int = 0,
              restore: Optional[Path] = None) -> StepReply:
        """Start the DEM (from the checkpoint directory ``restore``); the reply to ``first_step``."""

    def post(self, step: int, u_cells: np.ndarray) -> None:
        """The gas velocity after fluid step ``step``."""

    def reply(self, step: int) -> StepReply:
        """The answer to fluid step ``step``: the particles advanced with its gas velocity."""

    def save_checkpoint(self, step: int, directory: Path) -> None:
        """Put the DEM's state after fluid step ``step`` into the checkpoint being built."""

    def stop(self, timeout_s: float = 30.0) -> None:
        """End cleanly within ``timeout_s`` (the last outputs written); a failure raises."""

    def close(self) -> None:
        """Free what is left; safe to call twice."""


class GasPort(Protocol):
    """The gas side of a coupled run, one fluid step at a time."""

    name: str
    timing: object
    """an ``ExchangeTiming``: steps, write_s, wait_s, wait_cpu_s, read_s, wake"""

    @property
    def log_file(self) -> Path: ...

    @property
    def pid(self) -> Optional[int]:
        """The gas solver's process id while it runs, else None."""

    @property
    def running(self) -> bool: ...

    @property
    def exchange_path(self) -> Optional[Path]:
        """Where the gas exchanges its records while it runs."""

    def write_input(self, run_dir: Path) -> object: ...

    def checkpoint_time(self, time_s: float) -> str:
        """The name of the gas's serial time directory at ``time_s``, for a checkpoint."""

    def execute(self, run_dir: Path, *, coupler_pid: Optional[int] = None, first_step: int = 0) -> GasStep:
        """Start the gas; its state at ``first_step``."""

    def step(self, alpha: np.ndarray, ksl: np.ndarray, source: np.ndarray) -> GasStep:
        """Advance one fluid step with the particles' feed; the new state."""

    def stop(self, timeout_s: float = 60.0) -> int:
        """Ask the gas to stop (its last time directory written) and wait for it."""

    def kill(self) -> None:
        """End the gas's processes for sure."""
