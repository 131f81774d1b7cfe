"""The particles' half of each fluid step's exchange, computed where the particles are.

The coupler deals in cells only: it hands the particle side the gas velocity per cell and
gets back, per cell, the void fraction and the gas's drag terms for the next gas step, the
drag the particles received, and a census of the particles (``orchestrator.checks.census``).
Everything per particle (void-fraction shares, interpolation, drag, the force each particle
gets) happens in :class:`ParticleSide`, which runs in the coupler's process for a DEM that
lives there (``orchestrator.coupling.local``) and on every LIGGGHTS rank for its own
particles (``orchestrator.dem.liggghts.worker``), its per-cell sums reduced across the
ranks. What crosses a process boundary per fluid step therefore grows with the cells, not
with the particles.

Per fluid step n, with the state x_{n-1} and the gas velocity u_{n-1} the feed was prepared
with (``coupling/momentum.py`` gives the formulas):

    sequential: F_n = K'(u_n - w) with the gas velocity of step n; advance; prepare from x_n, u_n
    concurrent: F_n = K'(u_{n-1} - w) at once; advance (while the gas solves); prepare from x_n, u_n

so the two schedules differ only in which gas velocity the force uses and whether the DEM
waits for it before advancing.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable, Optional

import numpy as np

from ..checks.census import ParticleCensus, bounded_axes
from .momentum import GasFeed, particle_force, prepare_exchange, voids_of
from .voidfraction import VoidFraction, bound_gas_fraction

Reduce = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class CellFeed:
    """What the gas receives for one fluid step, per cell (the void-fraction check reads it too)."""

    alpha: np.ndarray  # (cells,) gas fraction, bounded to [alpha_min, 1]
    solid_volume: np.ndarray  # (cells,) m^3 of grain in each cell
    ksl: np.ndarray  # (cells,) 1/s
    source: np.ndarray  # (cells, 3) m/s2
    bounded_cells: int
    """cells whose gas fraction was raised to alpha_min"""

    @classmethod
    def from_solid(cls, solid_volume: np.ndarray, volumes: np.ndarray, alpha_min: float, ksl: np.ndarray,
                   source: np.ndarray) -> "CellFeed":
        """The feed with its gas fraction from the solid volume, bounded as the void fraction does."""
        vf = bound_gas_fraction(solid_volume, volumes, alpha_min)
        return cls(vf[0], solid_volume, ksl, source, vf[1])


@dataclass(frozen=True)
class StepReply:
    """The particle side's answer after a fluid step (or, at the start, after the initial state)."""

    step: int
    feed: CellFeed
    """for the gas's next step"""
    force_cells: np.ndarray
    """(cells, 3) N: the drag the particles received in this step, summed per cell by the drag's shares"""
    census: ParticleCensus
    """of the state after this step (and of the forces it was advanced with)"""


def held(scene, step: int) -> bool:
    """True while the grains are held against the wind (fluid step ``step`` ends at or before
    coupling.release_s): the gas feels them, they feel no drag."""
    c = scene.coupling
    return step * c.fluid_dt_s <= c.release_s * (1.0 + 1e-12)


class ParticleSide:
    """Per-particle exchange work for the particles of one process (or one MPI rank).

    ``reduce`` sums a per-cell array over the ranks (identity in one process); ``combine``
    merges the ranks' censuses (identity in one process; in MPI only rank 0's result is used).
    """

    def __init__(self, scene, mesh, speed_bound_m_s: float, reduce: Optional[Reduce] = None,
                 combine: Optional[Callable[[ParticleCensus], ParticleCensus]] = None):
        self.scene, self.mesh = scene, mesh
        self.volumes = mesh.volumes()
        self.speed_bound = speed_bound_m_s
        self.axes = bounded_axes(scene)
        self.reduce = reduce if reduce is not None else (lambda a: a)
        self.combine = combine if combine is not None else (lambda c: c)
        self.gas_feed: Optional[GasFeed] = None
        self.computed: Optional[np.ndarray] = None
        self.applied: Optional[np.ndarray] = None

    def voids(self, x: np.ndarray) -> VoidFraction:
        """The void fraction of this state, ahead of ``prepare`` (it needs no gas velocity)."""
        return voids_of(self.scene, self.mesh, self.volumes, x, reduce=self.reduce)

    def prepare(self, x: np.ndarray, v: np.ndarray, u_cells: np.ndarray,
                voids: Optional[VoidFraction] = None) -> CellFeed:
        """The feed of the next gas step from this state and the gas velocity now; ``voids`` is
        ``self.voids(x)`` when it was computed ahead."""
        self.gas_feed = prepare_exchange(self.scene, self.mesh, self.volumes, x, v, u_cells, reduce=self.reduce,
                                         voids=voids)
        f = self.gas_feed
        return CellFeed(f.alpha, f.voids.solid_volume, f.ksl, f.source, f.voids.bounded_cells)

    def force(self, step: int, u_cells: np.ndarray) -> np.ndarray:
        """The drag of fluid step ``step`` on each particle (zero while the grains are held)."""
        self.computed = particle_force(self.gas_feed, u_cells)
        self.applied = np.zeros_like(self.computed) if held(self.scene, step) else self.computed
        return self.applied

    def forces_finite(self) -> bool:
        """False when a computed force is not finite (on this rank: decide across ranks)."""
        return self.computed is None or bool(np.isfinite(self.computed).all())

    def force_cells(self) -> np.ndarray:
        """The applied drag summed per cell (zeros before the first step), over all ranks."""
        n = self.mesh.n_cells
        if self.applied is None:
            return self.reduce(np.zeros((n, 3)))
        return self.reduce(np.asarray(self.gas_feed.to_cells(self.applied, n)))

    def census(self, ids: np.ndarray, x: np.ndarray, v: np.ndarray) -> ParticleCensus:
        """The census of this state and of the last forces (finiteness of the computed ones, |F|
        of the applied ones), combined over ranks."""
        local = ParticleCensus.of(ids, x, v, self.axes, self.speed_bound, force=self.computed)
        if self.applied is not None and self.applied is not self.computed:
            local = replace(local, abs_force_sum_n=float(np.abs(self.applied).sum()))
        return self.combine(local)
