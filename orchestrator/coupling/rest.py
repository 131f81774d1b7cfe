"""When a coupled run may end early: its bed has been at rest long enough.

A threshold study asks whether transport outlives the splash of its start. Once every grain is
back at rest it stays at rest (measured to 2 s at u* = 0.4 and 0.45 m/s: docs/validation/
wind-tunnel.md, section 8), so ``coupling.stop_at_rest_s`` ends the run once |Q| has stayed below
``REST_Q_KG_M_S`` for that long after the release, instead of simulating a bed that does not move.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

REST_Q_KG_M_S = 1e-6
"""|Q| below this is a bed at rest: the creep of a settled bed is 1e-10 to 1e-9 kg/m/s, a single
grain hopping 1 d/s in the quickstart's box already carries 1e-5."""


@dataclass
class RestWatch:
    """Follows the Q samples of a run; ``sample`` says when the rest has lasted ``for_s``."""

    release_s: float
    for_s: Optional[float]
    since_s: Optional[float] = None
    """the time from which |Q| has stayed below REST_Q_KG_M_S (None: moving, or held)"""

    def sample(self, t_s: float, q_kg_m_s: float) -> bool:
        """Record the sample of time ``t_s``; True when the run should end at rest."""
        if t_s <= self.release_s or abs(q_kg_m_s) >= REST_Q_KG_M_S:
            self.since_s = None
            return False
        if self.since_s is None:
            self.since_s = t_s
        return self.for_s is not None and t_s - self.since_s >= self.for_s * (1.0 - 1e-9)  # round-off of n dt

    def replay(self, rows) -> None:
        """Follow the (t, Q) samples of the run so far (a restart), so that a rest that began
        before the checkpoint counts from its true start."""
        for t_s, q in rows:
            self.sample(t_s, q)
