"""Which cell along one mesh axis holds each coordinate, without a binary search.

Every fluid step locates every grain along x, y (and z), once for its own cell and once per
axis for the cells its sphere overlaps. ``np.searchsorted`` of 11,000 unsorted coordinates in
a graded axis costs about 0.3 ms per call; a lookup table indexed by ``floor((c - e_0) / h)``,
with ``h`` at most half the smallest cell, puts each coordinate at most one cell off, and one
comparison with each face of that cell finishes the job: about 3 times faster, and exactly the
cell the binary search gives (``clip(searchsorted(edges, c, "right") - 1, 0, n - 1)``:
coordinates below the first face go to the first cell, at or above the last face to the last).
"""

from __future__ import annotations

import numpy as np

TABLE_BINS_PER_SMALLEST_CELL = 2
"""Table bins across the smallest cell: at most one face falls in a bin, with room for round-off."""


class AxisLocator:
    """The cell index along one axis of the faces ``edges`` (increasing, n + 1 of them)."""

    def __init__(self, edges: np.ndarray):
        edges = np.asarray(edges, float)
        if edges.ndim != 1 or edges.size < 2 or not np.all(np.diff(edges) > 0):
            raise ValueError(f"cell faces must be an increasing 1-D array of at least 2 values, got {edges!r}")
        self.edges = edges.copy()
        self.edges.flags.writeable = False
        self.n_cells = edges.size - 1
        self.origin = float(edges[0])
        self.bin_width = float(np.diff(edges).min()) / TABLE_BINS_PER_SMALLEST_CELL
        self.inverse_bin_width = 1.0 / self.bin_width
        n_bins = int(np.ceil((edges[-1] - edges[0]) * self.inverse_bin_width)) + 1
        starts = self.origin + self.bin_width * np.arange(n_bins)
        self.table = np.clip(np.searchsorted(edges, starts, side="right") - 1, 0, self.n_cells - 1)
        self.last_bin = float(n_bins - 1)
        self.lower = edges[:-1].copy()
        self.lower[0] = np.nan  # compares false: nothing moves below the first cell or above the last
        self.upper = edges[1:].copy()
        self.upper[-1] = np.nan

    def cells(self, coords: np.ndarray) -> np.ndarray:
        """(N,) the cell of each coordinate (NaN goes to the first cell)."""
        c = np.asarray(coords, float)
        b = np.fmin(np.fmax((c - self.origin) * self.inverse_bin_width, 0.0), self.last_bin).astype(np.intp)
        i = self.table[b]
        i += c >= self.upper[i]
        i -= c < self.lower[i]
        return i
