"""A DEM that hands the coupler its particles (a :class:`HandOverDem`), seen as a particle side.

The coupler talks to every DEM the same way (``orchestrator.coupling.particle_side``): it
posts the gas velocity of each fluid step and gets a :class:`StepReply` back. A DEM that
computes its particle side itself (LIGGGHTS' worker, on its own ranks) does that directly;
this adapter does it for one that returns positions and velocities (the reference DEM, in
the coupler's process, and the light stand-ins of the unit tests): the per-particle work then
runs here, where that DEM's particles are.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional, Protocol

import numpy as np

from .particle_side import ParticleSide, StepReply


class HandOverDem(Protocol):
    """A DEM that returns its particles' state to the coupler's process (the reference DEM, the
    unit tests' stand-ins): :class:`LocalParticles` makes it a
    :class:`~orchestrator.coupling.ports.ParticlePort`.

    ``start()`` returns the initial (ids, x, v); ``send(n, force)`` hands over the forces of
    fluid step n, held for its DEM steps, and ``receive(n)`` returns the state (x, v) after
    them (``advance`` is both in turn). ``save_checkpoint(n, directory)`` puts the DEM's state
    after fluid step n into a checkpoint being built; ``start(..., restore=directory)``
    continues from one. ``stop(timeout_s)`` ends cleanly; ``close()`` is safe to call twice.
    """

    name: str
    label: str
    run_dir: Path
    timing: dict
    """seconds spent writing, waiting and reading exchanges"""

    @property
    def log_file(self) -> Path: ...

    @property
    def pid(self) -> Optional[int]:
        """The DEM's process id, None when it runs in the coupler's process."""

    def write_input(self) -> None: ...

    def start(self, first_step: int = 0, last_step: Optional[int] = None, checkpoint_every: int = 0,
              restore: Optional[Path] = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def send(self, step: int, force: np.ndarray) -> None: ...

    def receive(self, step: int) -> tuple[np.ndarray, np.ndarray]: ...

    def advance(self, step: int, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def save_checkpoint(self, step: int, directory: Path) -> None: ...

    def stop(self, timeout_s: float = 30.0) -> None: ...

    def close(self) -> None: ...


class LocalParticles:
    """The particle side of a :class:`HandOverDem` in this process (a ``ParticlePort``)."""

    def __init__(self, peer: HandOverDem, scene, mesh):
        self.peer = peer
        self.scene, self.mesh = scene, mesh
        self.concurrent = scene.coupling.schedule == "concurrent"
        self.last = 0

    name = property(lambda self: self.peer.name)
    label = property(lambda self: self.peer.label)
    run_dir = property(lambda self: self.peer.run_dir)
    timing = property(lambda self: self.peer.timing)
    log_file = property(lambda self: self.peer.log_file)
    pid = property(lambda self: self.peer.pid)

    def write_input(self) -> None:
        self.peer.write_input()

    def start(self, u_cells: np.ndarray, *, speed_bound_m_s: float, first_step: int = 0,
              last_step: Optional[int] = None, checkpoint_every: int = 0, restore: Optional[Path] = None) -> StepReply:
        """Start the DEM; the reply holds the initial state's census and the first feed."""
        self.side = ParticleSide(self.scene, self.mesh, speed_bound_m_s)
        self.ids, self.x, self.v = self.peer.start(first_step=first_step, last_step=last_step,
                                                   checkpoint_every=checkpoint_every, restore=restore)
        self.last = last_step if last_step is not None else self.scene.fluid_steps
        return self._reply(first_step, u_cells)

    def post(self, step: int, u_cells: np.ndarray) -> None:
        """The gas velocity after fluid step ``step``. Sequential: the DEM advances with it now."""
        self._u = u_cells
        if not self.concurrent:
            if self._advance_with(step, u_cells):
                self.x, self.v = self.peer.advance(step, self.side.applied)

    def reply(self, step: int) -> StepReply:
        if self.concurrent and self._sent:
            self.x, self.v = self.peer.receive(step)
        return self._reply(step, self._u)

    def _advance_with(self, step: int, u_cells: np.ndarray) -> bool:
        """The forces of ``step`` from ``u_cells``; False (no advance) when one is not finite."""
        self.side.force(step, u_cells)
        return self.side.forces_finite()

    def _reply(self, step: int, u_cells: np.ndarray) -> StepReply:
        census = self.side.census(self.ids, self.x, self.v)
        force_cells = self.side.force_cells()
        feed = self.side.prepare(self.x, self.v, u_cells)
        self._sent = False
        if self.concurrent and step < self.last and census.bad_force_id == 0:
            # the next step's forces from the gas velocity the feed was prepared with: the DEM
            # advances while the coupler runs the gas
            if self._advance_with(step + 1, u_cells):
                self.peer.send(step + 1, self.side.applied)
                self._sent = True
        return StepReply(step, feed, force_cells, census)

    def save_checkpoint(self, step: int, directory: Path) -> None:
        self.peer.save_checkpoint(step, directory)

    def stop(self, timeout_s: float = 30.0) -> None:
        self.peer.stop(timeout_s=timeout_s)

    def close(self) -> None:
        self.peer.close()
