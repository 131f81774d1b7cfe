"""The gas mesh of a scene, as blockMesh builds it from templates/openfoam/system/blockMeshDict.

One hex block, cells numbered x fastest, then y, then z (blockMesh's order); y
graded with simpleGrading: expansion ratio R = top cell / bottom cell, so the
cell heights grow geometrically by R**(1/(n-1)) from the bed up. With a bed zone
(``gas.mesh.bed_zone_m``, ``bed_zone_cells``) the block has two grading sections in y:
uniform rows from the floor to the zone's top, then the graded rows above it.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Optional

import numpy as np

from ..scene import Scene
from ..scene.model import Domain, GasMesh
from .locate import AxisLocator


def graded_edges(length: float, n: int, ratio: float) -> np.ndarray:
    """The n+1 face positions of n cells over [0, length] with last/first cell = ratio."""
    if n == 1 or abs(ratio - 1.0) < 1e-12:
        return np.linspace(0.0, length, n + 1)
    r = ratio ** (1.0 / (n - 1))
    sizes = r ** np.arange(n)
    sizes *= length / sizes.sum()
    edges = np.concatenate([[0.0], np.cumsum(sizes)])
    edges[-1] = length
    return edges


@dataclass(frozen=True)
class BlockMesh:
    nx: int
    ny: int
    nz: int
    x_edges: np.ndarray
    y_edges: np.ndarray
    z_edges: np.ndarray

    @property
    def n_cells(self) -> int:
        return self.nx * self.ny * self.nz

    @property
    def y_centres(self) -> np.ndarray:
        return 0.5 * (self.y_edges[1:] + self.y_edges[:-1])

    @property
    def y_faces(self) -> np.ndarray:
        """Heights of the interior y faces."""
        return self.y_edges[1:-1]

    def centres(self) -> np.ndarray:
        """(n_cells, 3) cell centres in blockMesh order."""
        xc = 0.5 * (self.x_edges[1:] + self.x_edges[:-1])
        yc = self.y_centres
        zc = 0.5 * (self.z_edges[1:] + self.z_edges[:-1])
        z, y, x = np.meshgrid(zc, yc, xc, indexing="ij")
        return np.column_stack([x.ravel(), y.ravel(), z.ravel()])

    def volumes(self) -> np.ndarray:
        dx, dy, dz = np.diff(self.x_edges), np.diff(self.y_edges), np.diff(self.z_edges)
        z, y, x = np.meshgrid(dz, dy, dx, indexing="ij")
        return (x * y * z).ravel()

    @cached_property
    def locators(self) -> tuple[AxisLocator, AxisLocator, AxisLocator]:
        """The cell-index lookups along x, y and z (built once per mesh: every fluid step uses them)."""
        return AxisLocator(self.x_edges), AxisLocator(self.y_edges), AxisLocator(self.z_edges)

    @cached_property
    def centre_locators(self) -> tuple[AxisLocator, Optional[AxisLocator], Optional[AxisLocator]]:
        """Lookups in the lattice of cell centres (linear interpolation): along x over the centres
        with one periodic image added at each end, along y and z over the centres (None for an
        axis of one cell)."""
        xc = 0.5 * (self.x_edges[1:] + self.x_edges[:-1])
        length = self.x_edges[-1] - self.x_edges[0]
        x_ext = np.concatenate([[xc[-1] - length], xc, [xc[0] + length]])

        def inner(edges):
            centres = 0.5 * (edges[1:] + edges[:-1])
            return AxisLocator(centres) if centres.size > 1 else None

        return AxisLocator(x_ext), inner(self.y_edges), inner(self.z_edges)

    def row_index(self) -> np.ndarray:
        """(n_cells,) the y row j of each cell."""
        return np.tile(np.repeat(np.arange(self.ny), self.nx), self.nz)

    def by_rows(self, values: np.ndarray) -> np.ndarray:
        """Average a per-cell array over x and z: one value per y row (homogeneous cases)."""
        v = np.asarray(values).reshape((self.nz, self.ny, self.nx) + np.asarray(values).shape[1:])
        return v.mean(axis=(0, 2))


def y_edges(height_m: float, mesh) -> np.ndarray:
    """Face heights of a scene's ``gas.mesh`` over [0, height_m]: the bed zone's uniform rows
    (if any), then ``cells_y`` rows graded by ``grading_y``."""
    if mesh.bed_zone_m is None:
        return graded_edges(height_m, mesh.cells_y, mesh.grading_y)
    zone = np.linspace(0.0, mesh.bed_zone_m, mesh.bed_zone_cells + 1)
    above = mesh.bed_zone_m + graded_edges(height_m - mesh.bed_zone_m, mesh.cells_y, mesh.grading_y)
    above[-1] = height_m
    return np.concatenate([zone, above[1:]])


def grading_sections(height_m: float, mesh) -> list[tuple[float, float, float]]:
    """blockMesh's multi-section y grading of a bed-zone mesh: (fraction of the height,
    fraction of the rows, expansion ratio) of the zone and of the graded rows above it."""
    rows = mesh.rows
    zone = mesh.bed_zone_m / height_m
    return [(zone, mesh.bed_zone_cells / rows, 1.0), (1.0 - zone, mesh.cells_y / rows, mesh.grading_y)]


def block_mesh(scene: Scene) -> BlockMesh:
    """The scene's gas mesh, made once per mesh and domain (its arrays are read-only: every stage
    of a run shares the one object and its cached geometry)."""
    if scene.gas is None:
        raise ValueError(f"scene {scene.name} has no [gas] section")
    return _block_mesh(scene.gas.mesh, scene.domain, scene.depth_m)


@lru_cache(maxsize=32)
def _block_mesh(m: GasMesh, dom: Domain, depth_m: float) -> BlockMesh:
    nz = 1 if dom.dimension == "2d" else m.cells_z
    edges = [np.linspace(0.0, dom.length_x_m, m.cells_x + 1), y_edges(dom.height_y_m, m),
             np.linspace(0.0, depth_m, nz + 1)]
    for e in edges:
        e.setflags(write=False)
    return BlockMesh(nx=m.cells_x, ny=m.rows, nz=nz, x_edges=edges[0], y_edges=edges[1], z_edges=edges[2])
