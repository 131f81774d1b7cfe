"""Is the sand saltating? Measures of the grains in the air over the second half of a run.

From the particle snapshots of the later half of the run (the first half is the start-up):
- the bed surface of each snapshot (orchestrator.stats.bed: where the packing falls to half its bulk);
- the fraction of grains whose centre is more than AIRBORNE_DIAMETERS diameters above it,
  averaged over the snapshots;
- the highest grain above the surface and the fastest grain;
- the flux profile q(h) = sum m u_x / (snapshots L_x depth dh) in FIT_BINS bins of height h
  above each snapshot's surface, and its exponential fit q0 exp(-h/lambda) over the
  bins wholly above the surface with at least MIN_SAMPLES samples (stats.transport's weighted
  fit), with its R^2 (of ln q, weighted) and the number of bins;
- the mean speed of the lowest mobile grains (centre within 1.5 d of the floor: the top of the
  frozen grains or the bottom wall) against that of the grains within one diameter of the
  surface: over a rough fixed bed the bottom of the mobile bed should be nearly at rest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .bed import measure_bed
from ..output.particles import particle_files, read_particles
from ..scene.model import FROZEN_TYPE
from ..scene import Scene
from .transport import fit_exponential

AIRBORNE_DIAMETERS = 10.0
"""A grain is in the air when its centre is more than this many diameters above the surface."""

MIN_SAMPLES = 10
"""Samples a q(h) bin needs to enter the exponential fit."""

FIT_BINS = 15
"""q(h) is binned in this many bins up to the 99th percentile of the grain heights above the
surface (at least one diameter each): a saltation layer a few mm or a few cm deep is resolved alike."""


@dataclass(frozen=True)
class Saltation:
    window_s: tuple[float, float]
    snapshots: int
    surface_m: float
    airborne_fraction: float
    highest_above_surface_m: float
    max_speed_m_s: float
    q0_kg_m2_s: float
    decay_length_m: float
    decay_r2: float
    decay_bins: int
    surface_speed_m_s: float
    """mean speed of the mobile grains within one diameter of the surface"""
    bottom_speed_m_s: float
    """mean speed of the lowest mobile grains (centre within one diameter of the floor: the top of
    the frozen grains, or the bottom wall)"""

    def as_dict(self) -> dict:
        return {f"saltation_{k}": v for k, v in asdict(self).items()}

    def line(self) -> str:
        fit = (
            f"q(h) decays exponentially over {self.decay_bins} bins with lambda = {self.decay_length_m * 1e3:.2f} mm"
            f" (R^2 = {self.decay_r2:.3f})"
            if np.isfinite(self.decay_length_m)
            else f"no exponential fit of q(h) ({self.decay_bins} usable bins)"
        )
        return (
            f"saltation ({self.window_s[0]:.3g}-{self.window_s[1]:.3g} s, {self.snapshots} snapshots):"
            f" {100 * self.airborne_fraction:.1f} % of the grains more than {AIRBORNE_DIAMETERS:g} d above the bed"
            f" surface ({self.surface_m * 1e3:.2f} mm), the highest {self.highest_above_surface_m * 1e3:.1f} mm"
            f" above it, the fastest at {self.max_speed_m_s:.3g} m/s; {fit}; the lowest grains move at"
            f" {self.bottom_speed_m_s:.2g} m/s, those at the surface at {self.surface_speed_m_s:.2g} m/s"
        )


def measure_saltation(scene: Scene, run_dir: Path, *, from_fraction: float = 0.5) -> Saltation | None:
    """Saltation measures over the snapshots from ``from_fraction`` of the run on (None without snapshots)."""
    files = particle_files(Path(run_dir))
    if not files:
        return None
    dt = scene.time.dem_dt_s
    t_end = files[-1][0] * dt
    chosen = [(s, p) for s, p in files if s * dt >= from_fraction * t_end]
    d = scene.particles.diameter_m
    area = scene.domain.length_x_m * scene.depth_m
    airborne, highest, fastest, surfaces, samples = [], 0.0, 0.0, [], []
    surface_speed, bottom_speed = [], []
    for step, path in chosen:
        frame = read_particles(path, step)
        y_s = measure_bed(scene, frame).surface_height_m
        y = frame.position_m[:, 1]
        h = y - y_s
        speed = np.linalg.norm(frame.velocity_m_s, axis=1)
        frozen = frame.types == FROZEN_TYPE
        floor = float((y[frozen] + frame.radius_m[frozen]).max()) if frozen.any() else 0.0
        mobile = ~frozen
        near_surface = mobile & (np.abs(h) < d)
        lowest = mobile & (y - floor < 1.5 * d)
        if near_surface.any():
            surface_speed.append(float(speed[near_surface].mean()))
        if lowest.any():
            bottom_speed.append(float(speed[lowest].mean()))
        surfaces.append(y_s)
        airborne.append(float(np.mean(h > AIRBORNE_DIAMETERS * d)))
        highest = max(highest, float(h.max()))
        fastest = max(fastest, float(np.linalg.norm(frame.velocity_m_s, axis=1).max()))
        above = h >= 0
        samples.append((h[above], frame.mass_kg[above] * frame.velocity_m_s[above, 0]))
    h_all = np.concatenate([a for a, _ in samples])
    mu_all = np.concatenate([b for _, b in samples])
    top = float(np.percentile(h_all, 99)) if h_all.size else d
    width = max(d, top / FIT_BINS)
    edges = np.arange(0.0, top + width, width)
    counts, _ = np.histogram(h_all, bins=edges)
    mu, _ = np.histogram(h_all, bins=edges, weights=mu_all)
    q = mu / (len(chosen) * area * width)
    centres = 0.5 * (edges[:-1] + edges[1:])
    mask = counts >= MIN_SAMPLES
    fit = fit_exponential(centres, q, counts, mask)
    r2 = _weighted_r2(centres, q, counts, mask, fit.q0, fit.lam_m)
    return Saltation(
        window_s=(chosen[0][0] * dt, chosen[-1][0] * dt),
        snapshots=len(chosen),
        surface_m=float(np.mean(surfaces)),
        airborne_fraction=float(np.mean(airborne)),
        highest_above_surface_m=highest,
        max_speed_m_s=fastest,
        q0_kg_m2_s=fit.q0,
        decay_length_m=fit.lam_m,
        decay_r2=r2,
        decay_bins=fit.bins_used,
        surface_speed_m_s=float(np.mean(surface_speed)) if surface_speed else float("nan"),
        bottom_speed_m_s=float(np.mean(bottom_speed)) if bottom_speed else float("nan"),
    )


def _weighted_r2(h, q, w, mask, q0, lam) -> float:
    sel = mask & np.isfinite(q) & (q > 0)
    if not (np.isfinite(q0) and np.isfinite(lam)) or sel.sum() < 3:
        return float("nan")
    y = np.log(q[sel])
    pred = np.log(q0) - h[sel] / lam
    ww = w[sel]
    ym = (ww * y).sum() / ww.sum()
    ss_tot = (ww * (y - ym) ** 2).sum()
    return float(1.0 - (ww * (y - pred) ** 2).sum() / ss_tot) if ss_tot > 0 else float("nan")
