"""Small scenes shared by the stability tests."""

from __future__ import annotations

import copy

from orchestrator.stability.cases import coupled_bed


def bed(name: str = "bed", u_star: float = 3.5, duration: float = 0.004, **kw) -> dict:
    """The suite's 150-grain coupled bed, short, with frequent snapshots."""
    data = coupled_bed(name, u_star, duration=duration, **kw)
    data["output"] = {"particles_interval_s": 2e-4, "thermo_interval_s": 1e-4}
    return copy.deepcopy(data)
