"""The bounds a run's state must keep, known before it starts: the overlaps of the initial positions
(a pre-flight finding, and the speed they release the grains at) and the particle and gas speeds
above which the watchdog (``orchestrator.runtime.watchdog``) stops a run as blown up."""

from __future__ import annotations

import math

import numpy as np

from ..scene import Scene
from ..scene.model import HertzContact
from .limits import DT_ERROR_FRACTION, LOG_LAW_SPEED_FACTOR, Finding

SPEED_FACTOR = 10.0
"""A particle faster than this multiple of the scene's largest reachable speed has blown up."""
GAS_SPEED_FACTOR = 10.0
"""Gas faster than this multiple of the particle speed bound has diverged."""
INITIAL_OVERLAP_WARN = 0.05
"""Initial overlaps above this fraction of d are reported (they are pushed apart at the release speed)."""
INITIAL_OVERLAP_ERROR = 0.25
"""Initial overlaps above this fraction of d are refused: a particle released from such an overlap
can be driven into a third one with a comparable overlap, and contact geometry at a quarter
diameter no longer resembles the contact law's."""

# ---------------------------------------------------------------- initial overlaps
def _pair_overlaps(scene: Scene, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, overlap) of every overlapping pair (periodic x honoured)."""
    from scipy.spatial import cKDTree

    d = scene.particles.diameter_m
    dom = scene.domain
    if pos.shape[0] < 2:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    lo = pos.min(axis=0)
    pts = pos - lo  # cKDTree's periodic box needs coordinates in [0, L)
    box = pts.max(axis=0) + 4.0 * d  # non-periodic directions: a box that never wraps
    if dom.periodic_x:
        pts[:, 0] = np.mod(pos[:, 0], dom.length_x_m)
        box[0] = dom.length_x_m
    tree = cKDTree(pts, boxsize=box)
    pairs = tree.query_pairs(d * (1.0 - 1e-12), output_type="ndarray")
    if pairs.size == 0:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    i, j = pairs[:, 0], pairs[:, 1]
    delta = pts[i] - pts[j]
    if dom.periodic_x:
        lx = dom.length_x_m
        delta[:, 0] -= lx * np.round(delta[:, 0] / lx)
    dist = np.linalg.norm(delta, axis=1)
    return i, j, d - dist


def wall_overlaps(scene: Scene, pos: np.ndarray) -> np.ndarray:
    """Overlap of every particle with the bottom/top walls the scene has (0 if none), m."""
    r = scene.particles.radius_m
    out = np.zeros(pos.shape[0])
    if scene.walls.bottom:
        out = np.maximum(out, r - pos[:, 1])
    if scene.walls.top:
        out = np.maximum(out, pos[:, 1] - (scene.domain.height_y_m - r))
    return np.maximum(out, 0.0)


def max_overlap_fraction(scene: Scene, pos: np.ndarray) -> float:
    """Largest pair or wall overlap, in particle diameters."""
    _, _, ov = _pair_overlaps(scene, np.asarray(pos, float))
    worst = float(ov.max()) if ov.size else 0.0
    worst = max(worst, float(wall_overlaps(scene, np.asarray(pos, float)).max(initial=0.0)))
    return worst / scene.particles.diameter_m


def _elastic_energy(scene: Scene, overlap: np.ndarray, m_eff: float, r_eff: float) -> np.ndarray:
    c = scene.contact
    if isinstance(c, HertzContact):
        y = c.youngs_modulus_pa / (2.0 * (1.0 - c.poisson_ratio**2))
        return 8.0 / 15.0 * y * math.sqrt(r_eff) * overlap**2.5
    return 0.5 * c.kn_n_m * overlap**2


def elastic_energy_j(scene: Scene, pos: np.ndarray) -> float:
    """Normal elastic energy stored in the overlaps of a configuration (pairs and walls), J."""
    pos = np.asarray(pos, float)
    r = scene.particles.radius_m
    m = scene.particles.mass_kg
    _, _, ov = _pair_overlaps(scene, pos)
    e = float(_elastic_energy(scene, ov, m / 2.0, r / 2.0).sum())
    w = wall_overlaps(scene, pos)
    e += float(_elastic_energy(scene, w[w > 0], m, r).sum())
    return e


def release_speed_m_s(scene: Scene, overlap_m: float) -> float:
    """Relative speed at which a pair initially overlapping by ``overlap_m`` separates (no damping)."""
    if overlap_m <= 0:
        return 0.0
    m_eff = scene.particles.mass_kg / 2.0
    e = float(_elastic_energy(scene, np.array([overlap_m]), m_eff, scene.particles.radius_m / 2.0)[0])
    return math.sqrt(2.0 * e / m_eff)


def initial_overlap_m(scene: Scene) -> float:
    """Largest overlap of the initial placement (pairs and walls), m. Only given grains (explicit,
    file) can overlap: random and lattice sites are spaced 1.05 d."""
    from ..initial.placement import given_grains

    given = given_grains(scene.particles)
    if given is None:
        return 0.0
    return max_overlap_fraction(scene, given.position_m) * scene.particles.diameter_m


def initial_overlap_findings(scene: Scene) -> list[Finding]:
    """Pre-flight findings for overlapping initial positions (a warning, or an error above
    ``INITIAL_OVERLAP_ERROR`` d, or when the release speed makes the time step too long)."""
    from ..scene.contact_theory import hertz_contact_time_s, hertz_effective_modulus

    d = scene.particles.diameter_m
    ov = initial_overlap_m(scene)
    frac = ov / d
    if frac <= INITIAL_OVERLAP_WARN:
        return []
    v = release_speed_m_s(scene, ov)
    msg = (f"particles.{scene.particles.placement}: initial positions overlap by up to {frac:.3f} d = {ov:.3g} m;"
           f" they are pushed apart at up to {v:.3g} m/s")
    if frac > INITIAL_OVERLAP_ERROR:
        return [Finding("error", "initial-overlap",
                        msg + f"; refused above {INITIAL_OVERLAP_ERROR} d: place the particles at least"
                        f" {(1 - INITIAL_OVERLAP_ERROR) * d:.3g} m apart (centre to centre), or let a"
                        " random/lattice placement settle")]
    c = scene.contact
    if isinstance(c, HertzContact):
        m = scene.particles.mass_kg
        tc = hertz_contact_time_s(m / 2.0, scene.particles.radius_m / 2.0,
                                  hertz_effective_modulus(c.youngs_modulus_pa, c.poisson_ratio), v, c.restitution)
        if scene.time.dem_dt_s > DT_ERROR_FRACTION * tc:
            return [Finding("error", "initial-overlap",
                            msg + f"; the Hertz contact at that speed lasts {tc:.3g} s, under 4 steps of"
                            f" dem_dt_s = {scene.time.dem_dt_s:.3g} s; suggested dem_dt_s <= {tc / 10:.3g} s")]
    return [Finding("warning", "initial-overlap", msg)]


# ---------------------------------------------------------------- bounds
def speed_bound_m_s(scene: Scene) -> float:
    """The particle speed above which the watchdog stops a run (see the module docstring)."""
    from ..scene.contact_theory import characteristic_impact_speed_m_s

    v = characteristic_impact_speed_m_s(scene)
    v = max(v, release_speed_m_s(scene, initial_overlap_m(scene)))
    return SPEED_FACTOR * v


def gas_speed_bound_m_s(scene: Scene) -> float:
    """Gas faster than this has diverged: GAS_SPEED_FACTOR x the larger of the pre-flight's
    log-law speed bound (30 u*) and the largest speed the grains can reach."""
    from ..scene.contact_theory import characteristic_impact_speed_m_s

    u_log = LOG_LAW_SPEED_FACTOR * scene.gas.u_star_m_s if scene.gas is not None else 0.0
    v = max(characteristic_impact_speed_m_s(scene), release_speed_m_s(scene, initial_overlap_m(scene)))
    return GAS_SPEED_FACTOR * max(u_log, v)
