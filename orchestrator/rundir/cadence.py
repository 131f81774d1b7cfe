"""When a run does what: one cadence of outputs, log lines, samples and checkpoints.

Counted in the steps of whoever uses it: fluid steps for the coupler and the LIGGGHTS worker of a
coupled run (:meth:`Cadence.fluid`), DEM steps for a dry run and the reference engine
(:meth:`Cadence.dem`). Outputs and log lines fall on multiples of their interval counted from step
0, so a restarted run writes at the very steps the uninterrupted one did; the checkpoint rule
(every ``checkpoint_every`` steps and at the segment's last one) is this one rule everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Optional

from ..scene import Scene

NEVER = -1
"""``checkpoint_every`` of a segment that writes no checkpoint (a run cut short, as benchmarks do)."""
AT_END = 0
"""``checkpoint_every`` of a run that checkpoints at its end only."""


@dataclass(frozen=True)
class Cadence:
    last: int
    """the segment's last step"""
    output_every: int
    """steps between particle snapshots (the coupler rewrites transport.csv at each)"""
    thermo_every: int
    """steps between log lines (the coupler samples the transport rate at each)"""
    checkpoint_every: int = AT_END
    """steps between checkpoints; AT_END: only at the last step; NEVER: none"""
    dem_steps: int = 1
    """DEM steps per step (a coupled run's DEM steps per fluid step)"""

    @classmethod
    def fluid(cls, scene: Scene, max_fluid_steps: Optional[int] = None) -> "Cadence":
        """A coupled run in fluid steps; ``max_fluid_steps`` cuts it short without checkpoints."""
        last = scene.fluid_steps if max_fluid_steps is None else min(scene.fluid_steps, max_fluid_steps)
        return cls(last=last, output_every=scene.fluid_steps_per_output, thermo_every=scene.fluid_steps_per_thermo,
                   checkpoint_every=scene.fluid_steps_per_checkpoint if max_fluid_steps is None else NEVER,
                   dem_steps=scene.coupling.dem_steps_per_fluid_step)

    @classmethod
    def dem(cls, scene: Scene) -> "Cadence":
        """A run in DEM steps (a dry run; the reference engine's outputs in either kind of run)."""
        return cls(last=scene.time.steps, output_every=scene.dem_steps_per_output,
                   thermo_every=scene.dem_steps_per_thermo, checkpoint_every=scene.dem_steps_per_checkpoint)

    def outputs(self, n: int) -> bool:
        return n % self.output_every == 0

    def thermo(self, n: int) -> bool:
        return n % self.thermo_every == 0

    def samples(self, n: int) -> bool:
        """A log line or sample at step n: on the thermo cadence and at the segment's end."""
        return self.thermo(n) or n == self.last

    def checkpoints(self, n: int) -> bool:
        ck = self.checkpoint_every
        return ck != NEVER and (n == self.last or (ck != AT_END and n % ck == 0))

    def stops(self, start: int, end: int, *other_every: int) -> Iterator[int]:
        """Steps in (start, end] where an output, a log line (or another cadence) falls, ascending,
        then ``end``: an engine that advances from stop to stop writes each output at its step."""
        everies = [e for e in (self.output_every, self.thermo_every, *other_every) if e > 0]
        cur = start
        while cur < end:
            cur = min(end, *((cur // e + 1) * e for e in everies))
            yield cur
