"""The interface every DEM implements (LIGGGHTS and the reference DEM), in two roles.

A :class:`DemSolver` runs a dry scene on its own: it renders its input into a run
directory, runs it, and reads its results back into the same :class:`DemResult`.
Its peer is the same DEM driven by the coupler one fluid step at a time: a
``orchestrator.coupling.ports.ParticlePort`` (LIGGGHTS' peer, which computes the particle side in its
worker) or a ``orchestrator.coupling.local.HandOverDem`` that the registry wraps in
``LocalParticles`` (the reference DEM).
Both write the same run directory layout (``orchestrator.rundir.layout``):

    log.<solver>             everything the solver printed
    post/particles_<step>.vtp   particle snapshots (orchestrator.output.particles)
    post/contacts_<step>.txt    contact snapshots, when asked (orchestrator.output.contacts)
    particles.pvd            ParaView time series of the snapshots

Each DEM is one folder, ``orchestrator/dem/<name>/``, holding its solver, its peer and
whatever they need (LIGGGHTS: its deck, its launch profile, the worker process).

Adding a third DEM:

1. create ``orchestrator/dem/<name>/`` with a ``DemSolver`` subclass (``name``, ``label``,
   ``input_files``, ``execute``, ``read_results``; ``results.collect_results`` reads the
   shared snapshot layout; ``execute`` writes checkpoints and continues from one) and a peer
   that satisfies ``ParticlePort`` or ``HandOverDem`` (``pid`` None when it runs in the
   coupler's process);
2. add one line to ``orchestrator.dem.registry.BACKENDS`` naming both classes and which port its
   peer is;
3. write the same outputs as the others (same snapshot steps, same fields), so that
   ``sandstorm compare``, the statistics and the report read them unchanged;
4. add it to the parametrised tests (``tests/dem/liggghts/test_liggghts_runs.py``, the coupled runs).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional


from ..rundir.layout import RunDir
from ..scene import Scene

NEIGHBOUR_SKIN_DIAMETERS = 0.5
"""Neighbour-list skin of every DEM, in particle diameters (the same lists, the same rebuilds)."""
CUTOFF_DIAMETERS = 1.0 + NEIGHBOUR_SKIN_DIAMETERS
"""Neighbour cutoff, contact distance plus skin, in diameters: the narrowest slab of the box an MPI
rank can be given, and LIGGGHTS' neighbour bin size."""

ProgressCallback = Callable[[int, int], None]
"""Called with (steps done, steps total) while a run advances."""


@dataclass(frozen=True)
class DemResult:
    run_dir: Path
    solver: str
    steps: int
    particle_count_start: int
    particle_count_end: int
    wall_time_s: float
    snapshots: tuple[tuple[int, Path], ...]
    contact_snapshots: tuple[tuple[int, Path], ...] = ()
    extra: dict = field(default_factory=dict)


class DemSolver(ABC):
    """write_input -> execute -> read_results, on one run directory."""

    name: str = "dem"
    label: str = "DEM"
    """How messages name the solver."""

    def __init__(self, scene: Scene):
        self.scene = scene

    @property
    def log_name(self) -> str:
        return f"log.{self.name}"

    def input_files(self) -> dict[str, str]:
        """The solver's input files, ``{path relative to the run directory: text}``."""
        return {}

    def write_input(self, run_dir: Path) -> None:
        """Write every input file the solver needs into ``run_dir``."""
        rd = RunDir(run_dir)
        rd.write(self.input_files())
        rd.post.mkdir(parents=True, exist_ok=True)

    @abstractmethod
    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None,
                restore: Optional[Path] = None) -> float:
        """Run to the scene's duration, committing a checkpoint (``orchestrator.rundir.checkpoint``) every
        ``output.checkpoint_interval_s`` and at the end; with ``restore`` (a checkpoint directory)
        continue from it. Return the wall time in s; raise SolverFailed on failure."""

    @abstractmethod
    def read_results(self, run_dir: Path) -> DemResult:
        """Read back what the run wrote; raise ResultReadError when it is incomplete."""
