"""Flat walls (LIGGGHTS ``wall/gran ... primitive type 1 yplane/zplane``).

A wall has the particles' material: the contact law uses m* = m and R* = R, and the
same Y*, G*, restitution and friction as a particle pair. The shear history is kept per
particle and zeroed when the particle is near the wall but not touching it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...scene import Scene


@dataclass(frozen=True)
class Wall:
    name: str
    axis: int  # 1 = y, 2 = z
    position_m: float


def scene_walls(scene: Scene) -> list[Wall]:
    walls = []
    if scene.walls.bottom:
        walls.append(Wall("bottom", 1, 0.0))
    if scene.walls.top:
        walls.append(Wall("top", 1, scene.domain.height_y_m))
    if scene.domain.dimension == "3d" and scene.domain.z_boundary == "walls":
        walls.append(Wall("z0", 2, 0.0))
        walls.append(Wall("z1", 2, scene.depth_m))
    return walls


def wall_candidates(x: np.ndarray, wall: Wall, reach: float) -> np.ndarray:
    """Indices of particles whose centre is within ``reach`` (radius + skin) of the wall."""
    return np.flatnonzero(np.abs(x[wall.axis] - wall.position_m) <= reach)
