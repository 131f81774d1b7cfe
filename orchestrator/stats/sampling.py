"""Per-snapshot sums on the base grid: the only thing the reading pass keeps of a snapshot.

A *sample* is one particle at one output time; it falls in the base bin of its
centre height. For every snapshot and base bin we keep the sums below (columns
of :data:`MOMENTS`). Means, covariances, densities and fluxes over any window
and any binning follow from sums of these rows, so a snapshot can be dropped as
soon as its row is written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..output.particles import ParticleFrame
from .grid import BaseGrid

MOMENTS = (
    "n",  # number of samples
    "m",  # sum of particle mass (kg)
    "vol",  # sum of particle volume (m3)
    "u",  # sum of u_p (streamwise velocity)
    "v",  # sum of v_p (vertical velocity)
    "uu",  # sum of u_p^2
    "vv",  # sum of v_p^2
    "uv",  # sum of u_p v_p
    "mu",  # sum of m_p u_p (streamwise mass flux)
    "mv",  # sum of m_p v_p
)
K = {name: i for i, name in enumerate(MOMENTS)}


@dataclass(frozen=True)
class SnapshotSums:
    moments: np.ndarray  # (M, len(MOMENTS))
    outside: int  # particles with centres outside [0, H] (not binned)
    flux_total: float  # sum of m_p u_p over every particle (kg m/s)
    y_mean: float  # centre-of-mass height (m)
    kinetic_energy: float  # translational, J


def snapshot_sums(frame: ParticleFrame, grid: BaseGrid) -> SnapshotSums:
    y = frame.position_m[:, 1]
    u = frame.velocity_m_s[:, 0]
    v = frame.velocity_m_s[:, 1]
    m = frame.mass_kg
    vol = (4.0 / 3.0) * np.pi * frame.radius_m**3
    idx = grid.index(y)
    inside = (idx >= 0) & (idx < grid.bins)
    i = idx[inside]
    cols = (np.ones_like(u), m, vol, u, v, u * u, v * v, u * v, m * u, m * v)
    out = np.zeros((grid.bins, len(MOMENTS)))
    for k, c in enumerate(cols):
        out[:, k] = np.bincount(i, weights=c[inside], minlength=grid.bins)
    mass = float(m.sum())
    return SnapshotSums(
        moments=out,
        outside=int((~inside).sum()),
        flux_total=float(np.sum(m * u)),
        y_mean=float(np.sum(m * y) / mass) if mass > 0 else float("nan"),
        kinetic_energy=float(0.5 * np.sum(m * (frame.velocity_m_s**2).sum(axis=1))),
    )
