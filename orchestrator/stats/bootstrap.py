"""Non-overlapping block bootstrap over time.

The window's snapshots are cut into consecutive blocks of L snapshots, L the
smallest whole number of snapshots longer than twice the integrated
correlation time of Q(t) (so neighbouring blocks are nearly independent); a
remainder shorter than L joins the last block. A replicate draws as many blocks
as there are, with replacement; its sums are the sums of the drawn blocks, and
every statistic (profile, fit, balance residual) is recomputed from them. The
bands are percentiles of the replicates: 16-84 % (one sigma for a normal
distribution) and 2.5-97.5 % (95 %).

Any quantity stored per snapshot (particle sums, contact sums, gas rows) is
assigned to the block that contains its time, so one set of replicate weights
serves all of them and the uncertainty of sums of stresses is joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PERCENTILES = (2.5, 16.0, 50.0, 84.0, 97.5)


@dataclass(frozen=True)
class Blocks:
    length: int  # snapshots per block (the last may be longer)
    count: int
    starts_s: np.ndarray  # (count,) time of the first snapshot of each block
    correlation_time_s: float
    warning: str = ""

    def block_of(self, times: np.ndarray) -> np.ndarray:
        """Block index of each time (times before the first block go to block 0)."""
        return np.clip(np.searchsorted(self.starts_s, np.asarray(times, dtype=float), side="right") - 1, 0, self.count - 1)


def make_blocks(times: np.ndarray, correlation_time_s: float, min_blocks: int = 4) -> Blocks:
    times = np.asarray(times, dtype=float)
    n = times.size
    if n == 0:
        raise ValueError("no snapshots in the window")
    dt = float(np.median(np.diff(times))) if n > 1 else 1.0
    length = max(1, int(np.floor(2.0 * correlation_time_s / dt)) + 1)
    warning = ""
    if n // length < min_blocks:
        new = max(1, n // min_blocks)
        warning = (
            f"only {n} snapshots in the window: blocks of {length} snapshots (> 2 x correlation time"
            f" {correlation_time_s:.3g} s) would give {n // length} blocks; using {new}-snapshot blocks"
            f" ({n // new} blocks), so the bands may be too narrow"
        )
        length = new
    count = max(1, n // length)
    if count < 2:
        warning = (warning + "; " if warning else "") + "a single block: no uncertainty can be estimated"
    starts = times[np.arange(count) * length]
    return Blocks(length, count, starts, float(correlation_time_s), warning)


def replicate_weights(blocks: int, replicates: int, seed: int = 0) -> np.ndarray:
    """(replicates, blocks) how often each block is drawn in each replicate."""
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, blocks, size=(replicates, blocks))
    w = np.zeros((replicates, blocks))
    rows = np.repeat(np.arange(replicates), blocks)
    np.add.at(w, (rows, draws.ravel()), 1.0)
    return w


def bands(samples: np.ndarray) -> dict[str, np.ndarray]:
    """Percentiles over axis 0 (replicates), ignoring NaN replicates; also the std."""
    s = np.asarray(samples, dtype=float)
    out = {}
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            pct = np.nanpercentile(s, PERCENTILES, axis=0)
            std = np.nanstd(s, axis=0, ddof=1) if s.shape[0] > 1 else np.full(s.shape[1:], np.nan)
    for p, v in zip(PERCENTILES, pct):
        out[f"p{p:g}".replace(".", "_")] = v
    out["std"] = std
    return out
