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


def _axis(coord: np.ndarray, locator, periodic_x: tuple[float, float] | None = None):
    """Lower centre index and weight of the upper one along one axis. ``locator`` is the mesh's
    lookup in this axis' centre lattice (``BlockMesh.centre_locators``: None for an axis of one
    cell; along x the centres with one periodic image at each end, ``periodic_x`` = (first face,
    length) of the box)."""
    if locator is None:
        return np.zeros(coord.size, int), np.zeros(coord.size, int), np.zeros(coord.size)
    lattice = locator.edges
    if periodic_x is not None:
        origin, length = periodic_x
        n = lattice.size - 2
        if n == 1:
            return np.zeros(coord.size, int), np.zeros(coord.size, int), np.zeros(coord.size)
        c = np.mod(coord - origin, length) + origin
        j = locator.cells(c)
        w = (c - lattice[j]) / (lattice[j + 1] - lattice[j])
        return (j - 1) % n, j % n, w
    j = locator.cells(coord)
    w = np.clip((coord - lattice[j]) / (lattice[j + 1] - lattice[j]), 0.0, 1.0)
    return j, j + 1, w


def _linear(mesh, u: np.ndarray, x: np.ndarray) -> np.ndarray:
    lx, ly, lz = mesh.centre_locators
    i0, i1, wx = _axis(x[:, 0], lx, (mesh.x_edges[0], mesh.x_edges[-1] - mesh.x_edges[0]))
    j0, j1, wy = _axis(x[:, 1], ly)
    if mesh.nz > 1:
        k0, k1, wz = _axis(x[:, 2], lz)
        layers = ((k0, 1 - wz), (k1, wz))
    else:  # one layer: the weights of a second would be zero
        layers = ((np.zeros(x.shape[0], int), None),)

    def at(k, j, i):
        return u[(k * mesh.ny + j) * mesh.nx + i]

    out = np.zeros((x.shape[0], u.shape[1]))
    for k, fz in layers:
        for j, fy in ((j0, 1 - wy), (j1, wy)):
            for i, fx in ((i0, 1 - wx), (i1, wx)):
                f = fx * fy if fz is None else fx * fy * fz
                out += f[:, None] * at(k, j, i)
    return out
