"""Gas volume fraction per fluid cell from particle positions.

Cell volumes are those of the gas mesh: dx dy d_p in 2D (the slab is one particle
diameter deep, as in the seed) and dx dy dz in 3D. Two models:

- ``centre``: each particle's whole volume goes to the cell holding its centre;
- ``smoothed``: each particle's volume is spread over the cells its sphere overlaps, with
  the fraction in each cell the product of the exact sphere-slab fractions along x and
  along y (and z in 3D). The fractions sum to one, so the solid volume is conserved
  exactly; the product form is exact for cells that cut the sphere in one direction only.
  Cells may be finer than the grain (a sphere then spans several rows): near a bed this
  resolves the solid fraction, and the wind, at the grain scale.

alpha_f = 1 - solid volume / cell volume, then bounded to [alpha_min, 1]; the number of
cells that needed the bound is returned so callers can report it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy import sparse


def sphere_slab_fraction(centre: np.ndarray, radius: float, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Fraction of a sphere's volume between two planes at lo and hi (along one axis).

    V(s) = pi (r^2 s - s^3 / 3) from -r to s is the cap-integrated volume; the fraction
    between a and b is (V(b) - V(a)) / (4/3 pi r^3), with a, b clipped to [-r, r].
    """
    a = np.clip(lo - centre, -radius, radius)
    b = np.clip(hi - centre, -radius, radius)

    def cumulative(s):
        return radius**2 * s - s * s * s / 3.0  # s * s * s: numpy's s**3 calls pow, 20x slower

    return (cumulative(b) - cumulative(a)) / (4.0 / 3.0 * radius**3)


@dataclass(frozen=True)
class VoidFraction:
    alpha: np.ndarray  # (n_cells,) gas fraction, bounded
    solid_volume: np.ndarray  # (n_cells,) particle volume per cell, m^3
    cell_of_particle: np.ndarray  # (N,) cell holding each centre
    bounded_cells: int  # cells raised to alpha_min
    shares: Optional[sparse.csr_matrix] = None
    """(N, n_cells) fraction of each particle's volume in each cell (rows sum to one); the smoothed
    model only (``centre``: the one cell of the centre)"""


def axis_cells(mesh, position_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, k): each point's cell along x (periodic), y and z."""
    lx, ly, lz = mesh.locators
    i = lx.cells(np.mod(position_m[:, 0], mesh.x_edges[-1]))
    j = ly.cells(position_m[:, 1])
    k = lz.cells(position_m[:, 2]) if mesh.nz > 1 else np.zeros_like(i)
    return i, j, k


def cell_index(mesh, position_m: np.ndarray, axes=None) -> np.ndarray:
    """The cell (blockMesh order: x fastest, then y, then z) holding each point; ``axes``: its
    :func:`axis_cells` when the caller has them."""
    i, j, k = axis_cells(mesh, position_m) if axes is None else axes
    return (k * mesh.ny + j) * mesh.nx + i


def void_fraction(mesh, position_m, radius_m: float, model: str = "centre", alpha_min: float = 0.3,
                  reduce=None, volumes: Optional[np.ndarray] = None, with_shares: bool = True) -> VoidFraction:
    """The void fraction of ``position_m``'s particles; with ``reduce`` (a sum over MPI ranks of a
    per-cell array) the particles are one rank's share and the solid volume is the ranks' sum.
    ``volumes``: the mesh's cell volumes, when the caller keeps them (each fluid step);
    ``with_shares=False`` skips building the smoothed model's sparse matrix (only a drag shared
    among cells needs it)."""
    position_m = np.asarray(position_m, float)
    vp = 4.0 / 3.0 * np.pi * radius_m**3
    axes = axis_cells(mesh, position_m)
    cells = cell_index(mesh, position_m, axes)
    shares = None
    if model == "centre":
        solid = vp * np.bincount(cells, minlength=mesh.n_cells).astype(float)
    elif model == "smoothed":
        overlap = sphere_overlaps(mesh, position_m, radius_m, axes)
        solid = vp * np.bincount(overlap.cells.ravel(), weights=overlap.weights.ravel(), minlength=mesh.n_cells)
        shares = overlap.matrix(mesh.n_cells) if with_shares else None
    else:
        raise ValueError(f"void fraction model {model!r} unknown; allowed: 'centre', 'smoothed'")
    if reduce is not None:
        solid = reduce(solid)
    alpha, bounded = bound_gas_fraction(solid, mesh.volumes() if volumes is None else volumes, alpha_min)
    return VoidFraction(alpha, solid, cells, bounded, shares)


def bound_gas_fraction(solid_volume: np.ndarray, volumes: np.ndarray, alpha_min: float) -> tuple[np.ndarray, int]:
    """alpha_f = 1 - solid / V bounded to [alpha_min, 1], and the number of cells raised to alpha_min."""
    raw = 1.0 - solid_volume / volumes
    return np.clip(raw, alpha_min, 1.0), int(np.count_nonzero(raw < alpha_min))


def _axis_weights(edges, coords, r, idx, periodic_length=None):
    """(N, 2m+1) the cells at offsets -m..+m around each centre's cell ``idx`` and their slab
    fractions, m = ceil(r / smallest cell): every cell the sphere can reach along this axis."""
    n_cells = len(edges) - 1
    if periodic_length is not None:
        coords = np.mod(coords, periodic_length)
    m = max(1, int(np.ceil(r / float(np.diff(edges).min()) - 1e-9)))
    if m == 1:
        return _next_cells_weights(edges, coords, r, idx, periodic_length is not None)
    offsets = np.arange(-m, m + 1)
    nb = idx[:, None] + offsets[None, :]
    if periodic_length is not None:
        shift = np.where(nb < 0, periodic_length, np.where(nb >= n_cells, -periodic_length, 0.0))
        nbw = np.mod(nb, n_cells)
        lo = edges[nbw] - shift
        hi = edges[nbw + 1] - shift
    else:
        nbw = np.clip(nb, 0, n_cells - 1)
        lo = np.where(nb < 0, -np.inf, edges[nbw])
        hi = np.where(nb >= n_cells, np.inf, edges[nbw + 1])
        lo = np.where(nb == 0, -np.inf, lo)  # the bed-side and top cells take what lies beyond
        hi = np.where(nb == n_cells - 1, np.inf, hi)
    w = sphere_slab_fraction(coords[:, None], r, lo, hi)
    valid = (nb >= 0) & (nb < n_cells) if periodic_length is None else np.ones_like(nb, bool)
    return nbw, np.where(valid, w, 0.0)


def _fraction_below(plane, centre, r):
    """Fraction of a sphere's volume below a plane across one axis: (2 + 3u - u^3) / 4, u the
    plane's offset from the centre in radii, clipped to [-1, 1]."""
    u = np.clip((plane - centre) * (1.0 / r), -1.0, 1.0)
    return 0.25 * (2.0 + u * (3.0 - u * u))


def _next_cells_weights(edges, coords, r, idx, periodic: bool):
    """:func:`_axis_weights` where no cell is thinner than the radius (m = 1): what lies below the
    centre's cell is all in the cell below, what lies above in the cell above, so two cap
    fractions give the three weights (the general path needs six slab ends per sphere)."""
    n_cells = len(edges) - 1
    below = _fraction_below(edges[idx], coords, r)
    above = 1.0 - _fraction_below(edges[idx + 1], coords, r)
    nb = idx[:, None] + np.array([-1, 0, 1])
    if periodic:
        nbw = np.mod(nb, n_cells)
    else:
        below = np.where(idx == 0, 0.0, below)  # the bed-side and top cells take what lies beyond
        above = np.where(idx == n_cells - 1, 0.0, above)
        nbw = np.clip(nb, 0, n_cells - 1)
    return nbw, np.column_stack([below, 1.0 - below - above, above])


@dataclass(frozen=True)
class SphereOverlaps:
    """The cells each sphere overlaps and the fraction of its volume in each: the same number of
    entries per sphere (zeros included, and repeated cells where a sphere is wider than the mesh
    along an axis: products and sums add them)."""

    cells: np.ndarray  # (N, entries) cell indices
    weights: np.ndarray  # (N, entries) volume fractions, each row summing to one

    def matrix(self, n_cells: int) -> sparse.csr_matrix:
        """(N, n_cells) as a sparse matrix, built row by row in place, with no sort."""
        n, per_row = self.cells.shape
        indptr = np.arange(n + 1) * per_row
        return sparse.csr_matrix((self.weights.reshape(-1), self.cells.reshape(-1), indptr), shape=(n, n_cells))


def sphere_overlaps(mesh, pos, r, axes=None) -> SphereOverlaps:
    """Each sphere's cells and volume fractions: the product of its exact sphere-slab fractions
    along x, y (and z); ``axes``: the centres' :func:`axis_cells` when the caller has them."""
    n = pos.shape[0]
    i, j, k = axis_cells(mesh, pos) if axes is None else axes
    ix, wx = _axis_weights(mesh.x_edges, pos[:, 0], r, i, periodic_length=mesh.x_edges[-1])
    iy, wy = _axis_weights(mesh.y_edges, pos[:, 1], r, j)
    if mesh.nz == 1:
        cell = iy[:, :, None] * mesh.nx + ix[:, None, :]
        weight = wy[:, :, None] * wx[:, None, :]
        per_row = ix.shape[1] * iy.shape[1]
        return SphereOverlaps(cell.reshape(n, per_row), weight.reshape(n, per_row))
    iz, wz = _axis_weights(mesh.z_edges, pos[:, 2], r, k)
    cell = (iz[:, None, None, :] * mesh.ny + iy[:, None, :, None]) * mesh.nx + ix[:, :, None, None]
    weight = wx[:, :, None, None] * wy[:, None, :, None] * wz[:, None, None, :]
    per_row = ix.shape[1] * iy.shape[1] * iz.shape[1]
    return SphereOverlaps(cell.reshape(n, per_row), weight.reshape(n, per_row))


def volume_shares(mesh, pos, r) -> sparse.csr_matrix:
    """(N, n_cells) fraction of each sphere's volume in each cell (:func:`sphere_overlaps`)."""
    return sphere_overlaps(mesh, pos, r).matrix(mesh.n_cells)
