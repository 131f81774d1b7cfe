"""Gas velocity at particle positions: the cell value, or linear between cell centres.

``linear`` is bilinear (trilinear in 3D) in the cell-centre lattice of the graded block
mesh: periodic in x, and held constant beyond the first and last cell centres in y (and z).
"""

from __future__ import annotations

import numpy as np


def interpolate(mesh, u_cells: np.ndarray, x: np.ndarray, method: str, cells: np.ndarray) -> np.ndarray:
    if method == "cell":
        return u_cells[cells]
    if method == "linear":
        return _linear(mesh, u_cells, x)
    raise ValueError(f"velocity interpolation {method!r} unknown; allowed: 'cell', 'linear'")


def _axis(edges: np.ndarray, coord: np.ndarray, periodic: bool, locator):
    """Lower centre index and weight of the upper one along one axis (``locator``: the mesh's
    lookup in this axis' centre lattice, the periodic one extended by an image at each end)."""
    centres = 0.5 * (edges[1:] + edges[:-1])
    n = centres.size
    if n == 1:
        return np.zeros(coord.size, int), np.zeros(coord.size, int), np.zeros(coord.size)
    if periodic:
        length = edges[-1] - edges[0]
        c = np.mod(coord - edges[0], length) + edges[0]
        ext = np.concatenate([[centres[-1] - length], centres, [centres[0] + length]])
        j = locator.cells(c)
        w = (c - ext[j]) / (ext[j + 1] - ext[j])
        lo = (j - 1) % n
        hi = j % n
        return lo, hi, w
    j = locator.cells(coord)
    w = np.clip((coord - centres[j]) / (centres[j + 1] - centres[j]), 0.0, 1.0)
    return j, j + 1, w


def _linear(mesh, u: np.ndarray, x: np.ndarray) -> np.ndarray:
    lx, ly, lz = mesh.centre_locators
    i0, i1, wx = _axis(mesh.x_edges, x[:, 0], True, lx)
    j0, j1, wy = _axis(mesh.y_edges, x[:, 1], False, ly)
    if mesh.nz > 1:
        k0, k1, wz = _axis(mesh.z_edges, x[:, 2], False, lz)
    else:
        k0 = k1 = np.zeros(x.shape[0], int)
        wz = np.zeros(x.shape[0])

    def at(k, j, i):
        return u[(k * mesh.ny + j) * mesh.nx + i]

    out = np.zeros((x.shape[0], u.shape[1]))
    for k, fz in ((k0, 1 - wz), (k1, wz)):
        for j, fy in ((j0, 1 - wy), (j1, wy)):
            for i, fx in ((i0, 1 - wx), (i1, wx)):
                out += (fx * fy * fz)[:, None] * at(k, j, i)
    return out
