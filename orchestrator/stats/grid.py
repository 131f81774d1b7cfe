"""Height grids: one fine base grid that every requested binning is an aggregate of.

The reading pass accumulates per-bin sums on a single *base grid* of ``M`` equal
bins over the domain height ``[0, H]`` (absolute y). ``M`` is chosen so that

* every requested number of equal bins ``N`` (the paper's 10 and 100, or the
  user's ``--bins``) divides ``M`` with ``M / N`` even, so each bin of an
  ``N``-binning is a whole number of base bins and its centre is a base edge
  (collision stresses, evaluated at base edges, are then available exactly at
  every bin centre);
* a base bin is at most a quarter of a particle diameter tall (the "fine grid
  near the bed" is the base grid itself, restricted to the bed region).

Because sums are additive, aggregating base-bin sums gives exactly the sums of
any coarser binning, so one reading pass serves every binning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np

MAX_BASE_BINS = 400_000


@dataclass(frozen=True)
class BaseGrid:
    height_m: float
    bins: int

    @property
    def width_m(self) -> float:
        return self.height_m / self.bins

    @property
    def edges(self) -> np.ndarray:
        return np.linspace(0.0, self.height_m, self.bins + 1)

    def index(self, y: np.ndarray) -> np.ndarray:
        """Base bin of each height; -1 / ``bins`` for heights outside ``[0, H]``."""
        i = np.floor(np.asarray(y, dtype=float) / self.width_m).astype(np.int64)
        i[np.asarray(y) == self.height_m] = self.bins - 1  # the top face belongs to the last bin
        return np.clip(i, -1, self.bins)


def base_grid(height_m: float, diameter_m: float, equal_bins: Iterable[int], max_width_diameters: float = 0.25) -> BaseGrid:
    ns = sorted({int(n) for n in equal_bins})
    if not ns or ns[0] < 1:
        raise ValueError(f"bin counts must be positive integers, got {ns}")
    unit = 1
    for n in ns:
        unit = math.lcm(unit, 2 * n)
    k = max(1, math.ceil(height_m / (unit * max_width_diameters * diameter_m)))
    m = unit * k
    if m > MAX_BASE_BINS:
        raise ValueError(
            f"bin counts {ns} need a base grid of {m} bins (more than {MAX_BASE_BINS}); choose bin counts"
            " with a smaller common multiple"
        )
    return BaseGrid(height_m=float(height_m), bins=m)


@dataclass(frozen=True)
class Binning:
    """A binning made of consecutive base bins ``[start[i], stop[i])``."""

    name: str
    label: str
    grid: BaseGrid
    start: np.ndarray  # (nb,) first base bin of each bin
    stop: np.ndarray  # (nb,) one past the last base bin

    @property
    def size(self) -> int:
        return int(self.start.size)

    @property
    def lower_m(self) -> np.ndarray:
        return self.start * self.grid.width_m

    @property
    def upper_m(self) -> np.ndarray:
        return self.stop * self.grid.width_m

    @property
    def centre_m(self) -> np.ndarray:
        return 0.5 * (self.lower_m + self.upper_m)

    @property
    def width_m(self) -> np.ndarray:
        return self.upper_m - self.lower_m

    @property
    def centre_edge_index(self) -> np.ndarray:
        """Base-edge index of each bin centre (exact when the bin spans an even number of base bins)."""
        return (self.start + self.stop) // 2

    def aggregate(self, base_values: np.ndarray, axis: int = -1) -> np.ndarray:
        """Sum base-bin values into this binning's bins (along ``axis``)."""
        a = np.asarray(base_values)
        axis = axis % a.ndim
        a = np.take(a, np.arange(self.start[0], self.stop[-1]), axis=axis)
        # contiguous bins: reduceat over the offsets relative to the first start
        return np.add.reduceat(a, self.start - self.start[0], axis=axis)


def equal_binning(grid: BaseGrid, n: int) -> Binning:
    per = grid.bins // n
    if per * n != grid.bins:
        raise ValueError(f"{n} bins do not divide the base grid of {grid.bins} bins")
    start = np.arange(n, dtype=np.int64) * per
    return Binning(f"bins{n}", f"{n} equal bins over the domain height", grid, start, start + per)


def fine_binning(grid: BaseGrid, top_m: float) -> Binning:
    """The base bins from the bottom to ``top_m`` (the fine grid near the bed)."""
    n = int(min(grid.bins, max(1, math.ceil(top_m / grid.width_m))))
    start = np.arange(n, dtype=np.int64)
    return Binning("fine", f"fine grid near the bed ({grid.width_m * 1e3:.3g} mm bins)", grid, start, start + 1)
