"""Initial particle positions and velocities, identical for every DEM solver.

``random`` picks distinct sites of a lattice whose spacing exceeds the diameter and
jitters each inside its own site, so particles never overlap and fill the region
uniformly in O(N). ``lattice`` fills sites in order from the bottom.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SceneError
from .scene import Scene

SITE_SPACING = 1.05
"""Lattice spacing in diameters; the rest of the site is jitter room."""


@dataclass(frozen=True)
class InitialState:
    position_m: np.ndarray  # (N, 3)
    velocity_m_s: np.ndarray  # (N, 3)
    angular_velocity_rad_s: np.ndarray  # (N, 3)


def fill_region(scene: Scene) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """Bounds of particle centres: (x0, x1), (y0, y1), (z0, z1)."""
    p = scene.particles
    r = p.radius_m
    dom = scene.domain
    x = (r, dom.length_x_m - r) if not dom.periodic_x else (0.0, dom.length_x_m)
    y0 = p.fill_y_min_m if p.fill_y_min_m is not None else r
    y0 = max(y0, r) if scene.walls.bottom else y0
    y1 = p.fill_y_max_m if p.fill_y_max_m is not None else dom.height_y_m - r
    if dom.dimension == "2d":
        z = (0.0, 0.0)
    elif dom.z_boundary == "walls":
        z = (r, scene.depth_m - r)
    else:
        z = (0.0, scene.depth_m)
    return x, (y0, y1), z


def initial_state(scene: Scene, source: str = "<scene>") -> InitialState:
    p = scene.particles
    n = p.count
    if p.placement == "explicit":
        pos = np.array([e.position_m for e in p.explicit], dtype=float)
        vel = np.array([e.velocity_m_s for e in p.explicit], dtype=float)
        omg = np.array([e.angular_velocity_rad_s for e in p.explicit], dtype=float)
        if scene.domain.dimension == "2d":
            if np.any(pos[:, 2] != 0) or np.any(vel[:, 2] != 0) or np.any(omg[:, :2] != 0):
                raise SceneError(source, [
                    "particles.explicit: in 2D, position z, velocity z and angular velocity x, y must be 0"
                ])
        _check_inside(scene, pos, source)
        return InitialState(pos, vel, omg)

    (x0, x1), (y0, y1), (z0, z1) = fill_region(scene)
    d = p.diameter_m
    s = SITE_SPACING * d
    periodic_x = scene.domain.periodic_x
    nx = int(np.floor((x1 - x0) / s)) if periodic_x else int(np.floor((x1 - x0) / s)) + 1
    ny = int(np.floor((y1 - y0) / s)) + 1
    if scene.domain.dimension == "2d":
        nz = 1
    elif scene.domain.z_boundary == "periodic":
        nz = int(np.floor((z1 - z0) / s))
    else:
        nz = int(np.floor((z1 - z0) / s)) + 1
    nx, ny, nz = max(nx, 1), max(ny, 1), max(nz, 1)
    sites = nx * ny * nz
    if sites < n:
        raise SceneError(source, [
            f"particles.count = {n} does not fit the fill region: at most {sites} non-overlapping"
            f" sites at spacing {SITE_SPACING} d; enlarge the domain or the fill_y range"
        ])
    rng = np.random.default_rng(p.seed)
    if p.placement == "random":
        chosen = np.sort(rng.choice(sites, size=n, replace=False))
        jitter = 0.5 * (s - d) * 0.999
    else:
        chosen = np.arange(n)
        jitter = 0.0
    iz, rem = np.divmod(chosen, nx * ny)
    iy, ix = np.divmod(rem, nx)
    pos = np.zeros((n, 3))
    pos[:, 0] = x0 + (ix + (0.5 if periodic_x else 0.0)) * s
    pos[:, 1] = y0 + iy * s
    if scene.domain.dimension == "3d":
        pos[:, 2] = z0 + (iz + (0.5 if scene.domain.z_boundary == "periodic" else 0.0)) * s
    if jitter > 0:
        dims = 2 if scene.domain.dimension == "2d" else 3
        pos[:, :dims] += rng.uniform(-jitter, jitter, size=(n, dims))
        # keep centres inside the fill bounds along bounded directions
        pos[:, 1] = np.clip(pos[:, 1], y0, y1)
        if not periodic_x:
            pos[:, 0] = np.clip(pos[:, 0], x0, x1)
        if dims == 3 and scene.domain.z_boundary == "walls":
            pos[:, 2] = np.clip(pos[:, 2], z0, z1)
    if periodic_x:
        pos[:, 0] %= scene.domain.length_x_m
    vel = np.tile(np.asarray(p.initial_velocity_m_s, dtype=float), (n, 1))
    if scene.domain.dimension == "2d":
        vel[:, 2] = 0.0
    return InitialState(pos, vel, np.zeros((n, 3)))


def _check_inside(scene: Scene, pos: np.ndarray, source: str) -> None:
    dom = scene.domain
    r = scene.particles.radius_m
    problems = []
    for i, (x, y, z) in enumerate(pos):
        if not (0.0 <= x <= dom.length_x_m):
            problems.append(f"particles.explicit[{i}].position_m x = {x} is outside [0, {dom.length_x_m}]")
        lo = r if scene.walls.bottom else 0.0
        hi = dom.height_y_m - (r if scene.walls.top else 0.0)
        if not (lo <= y <= hi):
            problems.append(f"particles.explicit[{i}].position_m y = {y} is outside [{lo:g}, {hi:g}]")
        if dom.dimension == "3d" and not (0.0 <= z <= scene.depth_m):
            problems.append(f"particles.explicit[{i}].position_m z = {z} is outside [0, {scene.depth_m}]")
    if problems:
        raise SceneError(source, problems)
