"""The Pareto front of accuracy against cost: the settings no other setting beats on both."""

from __future__ import annotations

import numpy as np


def pareto_front(cost, error) -> np.ndarray:
    """Mask of the points not dominated: no other point is at most as costly and at most as wrong,
    and strictly better in one. Points with a NaN cost or error are never on the front."""
    c = np.asarray(cost, dtype=float)
    e = np.abs(np.asarray(error, dtype=float))
    ok = np.isfinite(c) & np.isfinite(e)
    front = ok.copy()
    for i in np.nonzero(ok)[0]:
        better_eq = ok & (c <= c[i]) & (e <= e[i])
        strictly = (c < c[i]) | (e < e[i])
        if np.any(better_eq & strictly):
            front[i] = False
    return front
