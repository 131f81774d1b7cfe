"""The bed surface, found from the packing averaged over the statistics window.

Criterion (the one orchestrator.stats.bed applies to a single snapshot, here applied to
the window average and refined by interpolation):

1. solid fraction profile phi(y): particle volume per bin volume, averaged over
   the window's snapshots, in bins one particle diameter tall (whole base bins);
2. bulk value: the median of the non-empty bins below the height that holds half the
   solid volume (orchestrator.stats.bed.bulk_solid_fraction: the bed, however high grains fly);
3. surface y_s: the lowest height above one diameter from the bottom where
   phi falls to half the bulk value, linearly interpolated between the centres
   of the last bin above and the first bin below that level.

Heights in every profile are y - y_s: negative inside the bed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bed import bulk_solid_fraction
from .grid import BaseGrid
from .record import Serialisable


@dataclass(frozen=True)
class Surface(Serialisable):
    """The bed surface of a window and the packing profile it was found from."""

    height_m: float
    """y_s above the bottom, m"""
    bulk_solid_fraction: float
    """the bed's bulk solid fraction (1)"""
    profile_centres_m: np.ndarray
    """centres of the profile's bins (one diameter tall) above the bottom, m"""
    profile_solid_fraction: np.ndarray
    """window-mean solid fraction of those bins (1)"""
    method: str = "half of the bulk solid fraction (window average, bins one diameter tall)"

    def to_dict(self) -> dict:
        return {"height_m": self.height_m, "bulk_solid_fraction": self.bulk_solid_fraction, "method": self.method,
                "profile_centres_m": self.profile_centres_m, "profile_solid_fraction": self.profile_solid_fraction}


def find_surface(grid: BaseGrid, volume_sums: np.ndarray, snapshots: int, length_x_m: float, depth_m: float,
                 diameter_m: float) -> Surface:
    group = max(1, int(round(diameter_m / grid.width_m)))
    nb = grid.bins // group
    vol = np.asarray(volume_sums, dtype=float)[: nb * group].reshape(nb, group).sum(axis=1)
    width = group * grid.width_m
    phi = vol / (max(snapshots, 1) * length_x_m * width * depth_m)
    centres = (np.arange(nb) + 0.5) * width
    occupied = np.nonzero(phi > 0)[0]
    if occupied.size == 0:
        return Surface(0.0, 0.0, centres, phi)
    top = int(occupied.max())
    bulk = bulk_solid_fraction(phi, centres, diameter_m)
    half = 0.5 * bulk
    below = np.nonzero((phi < half) & (centres > diameter_m))[0]
    if below.size == 0:
        return Surface(float((top + 1) * width), bulk, centres, phi)
    j = int(below[0])
    if j == 0:
        return Surface(float(centres[0]), bulk, centres, phi)
    p0, p1 = phi[j - 1], phi[j]
    frac = float(np.clip((p0 - half) / (p0 - p1), 0.0, 1.0)) if p0 != p1 else 0.5
    y_s = centres[j - 1] + frac * width
    return Surface(float(y_s), bulk, centres, phi)
