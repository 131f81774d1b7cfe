"""The DEMs a run can use, by the name given to ``--dem``: one lookup, one error.

Each entry names a DEM's two classes (``orchestrator.dem.base``): the solver that runs a
dry scene and the peer the coupler drives. They are imported only when asked for, so a
DEM whose dependencies are missing does not stop the others.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import import_module
from pathlib import Path
from typing import Optional

from ..coupling.local import LocalParticles
from ..coupling.ports import ParticlePort
from ..errors import SandstormError, UsageError
from ..scene import Scene
from .base import DemSolver


@dataclass(frozen=True)
class DemBackend:
    solver: str
    """``module:Class`` of its DemSolver"""
    peer: str
    """``module:Class`` of its peer"""
    hands_over_particles: bool = False
    """its peer is a ``HandOverDem`` (the particle side then runs in the coupler's process), else a
    ``ParticlePort`` (it computes the particle side itself)"""
    parallel: bool = False
    """whether both take ``ranks`` (MPI ranks) in their constructor"""


BACKENDS = {
    "liggghts": DemBackend("orchestrator.dem.liggghts.runner:LiggghtsSolver", "orchestrator.dem.liggghts.peer:LiggghtsPeer",
                           parallel=True),
    "reference": DemBackend("orchestrator.dem.reference.solver:ReferenceDem", "orchestrator.dem.reference.peer:ReferencePeer",
                            hands_over_particles=True),
}


def available() -> tuple[str, ...]:
    return tuple(BACKENDS)


def require(name: str) -> str:
    """``name`` if it is a DEM of this registry, else a UsageError naming the allowed ones."""
    if name not in BACKENDS:
        raise UsageError(f"--dem {name!r} is not a known solver; allowed: {', '.join(BACKENDS)}")
    return name


def make_solver(name: str, scene: Scene, ranks: int = 1, **kwargs) -> DemSolver:
    """The DEM ``name`` as a solver of ``scene`` on ``ranks`` MPI ranks (``kwargs`` go to its
    constructor)."""
    return _load(name, "solver")(scene, **_with_ranks(name, ranks, kwargs))


def make_peer(name: str, scene: Scene, run_dir: Path, mesh, exchange_dir: Optional[Path] = None,
              ranks: int = 1) -> ParticlePort:
    """The DEM ``name`` as the coupler's particle port in ``run_dir`` on ``ranks`` MPI ranks, over the
    gas ``mesh``; a DEM in its own process exchanges through ``exchange_dir`` (default: in the run
    directory)."""
    peer = _load(name, "peer")(scene, Path(run_dir), exchange_dir=exchange_dir, **_with_ranks(name, ranks, {}))
    return LocalParticles(peer, scene, mesh) if BACKENDS[name].hands_over_particles else peer


def _with_ranks(name: str, ranks: int, kwargs: dict) -> dict:
    backend = BACKENDS.get(name)
    if backend is None or not backend.parallel:
        if ranks != 1:
            parallel = ", ".join(k for k, b in BACKENDS.items() if b.parallel)
            raise SandstormError(f"--dem-ranks = {ranks}: --dem {name!r} runs on one rank; allowed: 1"
                                 f" (or --dem {parallel})")
        return kwargs
    return {**kwargs, "ranks": ranks}


def _load(name: str, role: str):
    target = getattr(BACKENDS[require(name)], role)
    module, cls = target.split(":")
    try:
        return getattr(import_module(module), cls)
    except (ImportError, AttributeError) as exc:
        raise SandstormError(f"--dem {name!r}: solver unavailable ({exc})") from None
