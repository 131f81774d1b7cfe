"""The DEM solvers a run can use, by the name given to ``--dem``."""

from __future__ import annotations

from importlib import import_module

from ..errors import SandstormError
from ..scene import Scene
from .base import DemSolver

SOLVERS = {
    "liggghts": "orchestrator.dem.liggghts.runner:LiggghtsSolver",
    "reference": "orchestrator.dem.reference.solver:ReferenceDem",
}


def make_solver(name: str, scene: Scene) -> DemSolver:
    try:
        target = SOLVERS[name]
    except KeyError:
        raise SandstormError(f"--dem {name!r} is not a known solver; allowed: {', '.join(SOLVERS)}") from None
    module, cls = target.split(":")
    try:
        return getattr(import_module(module), cls)(scene)
    except (ImportError, AttributeError) as exc:
        raise SandstormError(f"--dem {name!r}: solver unavailable ({exc})") from None
