"""The trials of a fault campaign, drawn from a seed: which fault, on which DEM, when."""

from __future__ import annotations

import random
from dataclasses import dataclass

KINDS = ("kill-coupler", "kill-worker", "kill-sandfoam", "term-coupler", "disk-full")
"""SIGKILL of the coupler (``sandstorm run``), of the LIGGGHTS worker, of sandFoam; SIGTERM of
the coupler; the run directory's file system filling up (a small tmpfs: ENOSPC)."""
DEM_ONLY = {"kill-worker": "liggghts"}
"""Faults that exist with one DEM only (the reference DEM runs inside the coupler)."""
EARLIEST, LATEST = 0.05, 0.9
"""The fault falls in this fraction of the reference run's live time (or of its disk growth)."""


@dataclass(frozen=True)
class Trial:
    index: int
    kind: str
    dem: str
    fraction: float
    """when: the fraction of the uninterrupted run's live wall time (disk-full: of its bytes written)"""


def draw(n: int, seed: int) -> list[Trial]:
    """``n`` trials: the fault kinds in shuffled rounds (each kind once per round); a kind valid for
    both DEMs alternates between the reference DEM (first) and LIGGGHTS, so both are tested."""
    rng = random.Random(seed)
    kinds: list[str] = []
    while len(kinds) < n:
        round_ = list(KINDS)
        rng.shuffle(round_)
        kinds += round_
    seen: dict[str, int] = {}
    trials = []
    for i, kind in enumerate(kinds[:n]):
        k = seen.get(kind, 0)
        seen[kind] = k + 1
        dem = DEM_ONLY.get(kind, "reference" if k % 2 == 0 else "liggghts")
        trials.append(Trial(i, kind, dem, rng.uniform(EARLIEST, LATEST)))
    return trials
