"""The wind over the bed at the end of a coupled run, as a log law (the resting-bed check).

The gas velocity rows are averaged over the gas time directories of the later part of the
run and fitted with stats.loglaw (the kappa of the closure in force), above a reference
height ``crest_m``: for a frozen bed the top of its highest grain, otherwise the bed surface
of the last snapshot. Two fits: all of u*, z0 and the origin free (the report's), and, since
over a resting bed the steady stress is the imposed one at every height, z0 and the origin
with u* = the imposed u* (well posed where the free fit trades the origin against z0). Over a
resting grain bed z0 should lie between d/40 and d/8 (Bagnold d/30; Nikuradse k_s = 2-3 d
gives d/15-d/10) and the origin within about one diameter of the crest.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .bed import measure_bed
from ..gas.closure import log_law_kappa
from ..gas.foam_case import FoamCase
from ..inputs.mesh import block_mesh
from ..output.particles import particle_files, read_particles
from ..scene.model import FROZEN_TYPE
from ..rundir.layout import RunDir
from ..scene import Scene
from .loglaw import FixedStarFit, LogLawFit, fit_log_law, fit_log_law_known_u_star

LOWER_D = 3.0
"""The fit starts this many diameters above the reference height (above the roughness sublayer,
where the length is still damped; the report's fit starts there too)."""
UPPER_FRACTION = 0.5
"""... and ends at this fraction of the domain height (the constant-stress layer)."""
RESTING_REFERENCE = "top of the frozen grains"
RESTING_MOBILE_FRACTION = 0.01
"""A bed is a resting (frozen) one when at most this fraction of its grains are mobile: its
reference height is then the top of the frozen grains."""
DEPTH_D = 10.0
"""The origin is scanned this many diameters below the reference height."""
ABOVE_D = 2.0
"""... and, with u* known, from this many diameters above it (the model's origin can sit above the
highest grain when the length near the bed is damped)."""


@dataclass(frozen=True)
class BedWind:
    fit: LogLawFit
    """u*, z0 and origin all fitted (the report's fit)"""
    known: FixedStarFit
    """u* = the imposed one (exact over a resting bed in the steady state): z0 and origin only"""
    crest_m: float
    reference: str
    """what crest_m is: 'top of the frozen grains' or 'bed surface of the last snapshot'"""
    times_s: tuple[float, float]
    fields: int
    diameter_m: float
    imposed_u_star_m_s: float
    closure: str

    @property
    def resting(self) -> bool:
        return self.reference == RESTING_REFERENCE

    @property
    def z0_over_d(self) -> float:
        """z0 / d of the known-u* fit (resting beds) or of the free fit"""
        z0 = self.known.z0_m if self.resting else self.fit.z0_m
        return z0 / self.diameter_m

    @property
    def origin_depth_over_d(self) -> float:
        """depth of the origin below the reference height, in diameters (negative: above it)"""
        depth = self.crest_m - self.known.origin_m if self.resting else self.fit.origin_depth_m
        return depth / self.diameter_m

    def line(self) -> str:
        f = self.fit
        head = f"wind over the bed ({self.closure}, {self.fields} gas fields {self.times_s[0]:.3g}-{self.times_s[1]:.3g} s):"
        if not f.ok:
            return f"{head} no log-law fit ({f.rows} rows above the {self.reference})"
        free = (f"log law with u* = {f.u_star_m_s:.3g} m/s (imposed {self.imposed_u_star_m_s:.3g}, kappa {f.kappa:.3g}),"
                f" z0 = {f.z0_m * 1e6:.3g} um = {_in_diameters(f.z0_m / self.diameter_m)},"
                f" origin {f.origin_depth_m / self.diameter_m:.2f} d below the {self.reference}")
        if not self.resting:
            return f"{head} {free}"
        k = self.known
        return (f"{head} with the imposed u*, z0 = {k.z0_m * 1e6:.3g} um = {_in_diameters(self.z0_over_d)} and the origin"
                f" {_above_below(self.origin_depth_over_d)} the {self.reference}; all free: {free}")


def wind_over_bed(scene: Scene, run_dir: Path, *, from_fraction: float = 0.5) -> BedWind | None:
    """The log-law fit of the late gas fields of a coupled run (None without gas fields)."""
    if scene.gas is None:
        return None
    case = FoamCase(RunDir(run_dir).gas)
    dirs = [(t, p) for t, p in case.times() if t > 0]
    if not dirs:
        return None
    t_end = dirs[-1][0]
    chosen = [(t, p) for t, p in dirs if t >= from_fraction * t_end and (p / "U").is_file()]
    mesh = block_mesh(scene)
    u = np.mean([mesh.by_rows(case.field(p, "U", mesh.n_cells)[:, 0]) for _, p in chosen], axis=0)
    crest, reference = _reference_height(scene, Path(run_dir))
    d = scene.particles.diameter_m
    kappa = log_law_kappa(scene.gas.turbulence) or 0.41
    upper = UPPER_FRACTION * scene.domain.height_y_m
    fit = _free_fit(mesh.y_centres, u, crest, d, upper, kappa)
    known = fit_log_law_known_u_star(mesh.y_centres, u, crest + LOWER_D * d, upper,
                                     (crest - DEPTH_D * d, crest + ABOVE_D * d), u_star=scene.gas.u_star_m_s,
                                     kappa=kappa)
    return BedWind(fit, known, crest, reference, (chosen[0][0], chosen[-1][0]), len(chosen), d,
                   scene.gas.u_star_m_s, scene.gas.turbulence)


def _free_fit(y: np.ndarray, u: np.ndarray, crest: float, d: float, upper: float, kappa: float) -> LogLawFit:
    """u*, z0 and the origin free, the origin scanned from ABOVE_D d above the crest to DEPTH_D d
    below it: the surface of a bed of mobile grains is known to a bin (a diameter), and an origin
    held below its true height biases u* up (by 25 % over a deposited bed at rest)."""
    lifted = crest + ABOVE_D * d
    fit = fit_log_law(y, u, lifted, LOWER_D * d - ABOVE_D * d, upper, (DEPTH_D + ABOVE_D) * d, kappa=kappa)
    return replace(fit, origin_depth_m=fit.origin_depth_m - ABOVE_D * d)


def _reference_height(scene: Scene, run_dir: Path) -> tuple[float, str]:
    files = particle_files(run_dir)
    if not files:
        return 0.0, "bottom"
    frame = read_particles(files[-1][1], files[-1][0])
    frozen = frame.types == FROZEN_TYPE
    if frozen.any() and (~frozen).sum() <= RESTING_MOBILE_FRACTION * frame.count:
        top = frame.position_m[frozen, 1] + frame.radius_m[frozen]
        return float(top.max()), RESTING_REFERENCE
    return measure_bed(scene, frame).surface_height_m, "bed surface of the last snapshot"


def _in_diameters(x: float) -> str:
    return f"{x:.2g} d" if x >= 1 else f"d/{1 / x:.0f}"


def _above_below(depth_d: float) -> str:
    return f"{depth_d:.2f} d below" if depth_d >= 0 else f"{-depth_d:.2f} d above"
