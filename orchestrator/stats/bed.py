"""Bed measures from one particle snapshot: packing profile, bed height, packing fraction.

The solid fraction profile bins particle volume by centre height (bins one diameter
tall). The bed surface is where that profile falls below half its bulk value (the median packing
below the height holding half the solid, see bulk_solid_fraction); the
packing fraction is the mean over the bulk, one diameter away from the bottom wall
and two below the surface. In 2D the area fraction of the disks (pi d^2/4 per
particle) is reported as well: it is 3/2 of the slab volume fraction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..output.particles import ParticleFrame
from ..scene import Scene


@dataclass(frozen=True)
class BedMeasure:
    bin_edges_m: np.ndarray
    solid_fraction: np.ndarray  # slab volume fraction per bin
    surface_height_m: float
    packing_fraction: float  # slab volume fraction in the bulk
    packing_fraction_std: float  # spread of the bulk bins
    area_fraction_2d: float | None

    def as_dict(self) -> dict:
        return {
            "bed_surface_height_m": self.surface_height_m,
            "packing_fraction_volume": self.packing_fraction,
            "packing_fraction_volume_std": self.packing_fraction_std,
            "packing_fraction_area_2d": self.area_fraction_2d,
        }


def solid_fraction_profile(scene: Scene, frame: ParticleFrame, bin_m: float | None = None):
    d = scene.particles.diameter_m
    bin_m = bin_m or d
    h = scene.domain.height_y_m
    edges = np.arange(0.0, h + bin_m, bin_m)
    vol = (4.0 / 3.0) * np.pi * frame.radius_m**3
    sums, _ = np.histogram(frame.position_m[:, 1], bins=edges, weights=vol)
    cell = scene.domain.length_x_m * bin_m * scene.depth_m
    return edges, sums / cell


def bulk_solid_fraction(phi: np.ndarray, centres: np.ndarray, diameter_m: float) -> float:
    """The bed's bulk packing: the median of the occupied bins below the height that holds half the solid.

    The bed holds most of the grains even in intense saltation, so the lower half of the solid
    volume lies in the bed, however high the highest grain flies; the bin at the floor (packed
    against the wall) is left out when there are others.
    """
    phi = np.asarray(phi, dtype=float)
    total = phi.sum()
    if total <= 0:
        return 0.0
    half_height = centres[int(np.searchsorted(np.cumsum(phi), 0.5 * total))]
    sel = (phi > 0) & (centres <= half_height)
    inner = sel & (centres > diameter_m)
    sel = inner if inner.any() else sel
    return float(np.median(phi[sel]))


def measure_bed(scene: Scene, frame: ParticleFrame) -> BedMeasure:
    d = scene.particles.diameter_m
    edges, phi = solid_fraction_profile(scene, frame)
    centres = 0.5 * (edges[:-1] + edges[1:])
    occupied = phi > 0
    if not occupied.any():
        return BedMeasure(edges, phi, 0.0, 0.0, 0.0, None)
    top_bin = int(np.nonzero(occupied)[0].max())
    bulk_guess = bulk_solid_fraction(phi, centres, d)
    below = np.nonzero(phi < 0.5 * bulk_guess)[0]
    below = below[centres[below] > d]
    surface_bin = int(below[0]) if below.size else top_bin + 1
    surface = float(edges[surface_bin])
    bulk = (centres > 1.0 * d) & (centres < surface - 2.0 * d)
    if bulk.sum() < 1:
        bulk = (centres < surface) & occupied
    pf = float(phi[bulk].mean()) if bulk.any() else float("nan")  # no bed (grains in the air): no packing
    pf_std = float(phi[bulk].std(ddof=1)) if bulk.sum() > 1 else float("nan")
    area = 1.5 * pf if scene.domain.dimension == "2d" else None
    return BedMeasure(edges, phi, surface, pf, pf_std, area)


def contacts_per_height(scene: Scene, contact_mid_y: np.ndarray, edges: np.ndarray) -> np.ndarray:
    counts, _ = np.histogram(contact_mid_y, bins=edges)
    return counts
