"""When the reference DEM writes: a thermo line every ``thermo_every`` steps and a snapshot
every ``dump_every`` steps, counted from step 0, in standalone and coupled runs alike.

The engine advances from one such step to the next (:meth:`Cadence.stops`), so an output
always sees the state of exactly its step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

from ...scene import Scene


@dataclass(frozen=True)
class Cadence:
    """The output steps of a scene's DEM."""

    dump_every: int
    """DEM steps between particle (and contact) snapshots"""
    thermo_every: int
    """DEM steps between thermo lines"""

    @classmethod
    def of(cls, scene: Scene) -> "Cadence":
        return cls(scene.dem_steps_per_output, scene.dem_steps_per_thermo)

    def thermo(self, step: int) -> bool:
        return step % self.thermo_every == 0

    def snapshot(self, step: int) -> bool:
        return step % self.dump_every == 0

    def stops(self, start: int, end: int, *other_every: int) -> Iterator[int]:
        """Steps in (start, end] where an output (or another cadence) falls, ascending, then ``end``."""
        everies = (self.dump_every, self.thermo_every, *other_every)
        cur = start
        while cur < end:
            cur = min(end, *((cur // e + 1) * e for e in everies))
            yield cur
