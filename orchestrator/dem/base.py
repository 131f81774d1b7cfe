"""The interface every DEM solver implements (LIGGGHTS and the reference DEM).

A solver renders its input into a run directory, runs it, and reads its results
back into the same :class:`DemResult`. The run directory layout is shared:

    run.json                 resolved scene and derived numbers (written by the CLI)
    log.<solver>             everything the solver printed
    post/particles_<step>.vtp   particle snapshots (orchestrator.output.particles)
    post/contacts_<step>.txt    contact snapshots, when asked (orchestrator.output.contacts)
    particles.pvd            ParaView time series of the snapshots
    summary.json             what the run measured (orchestrator.summary)
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..rundir import RunDir
from ..scene import Scene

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
    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None) -> float:
        """Run to the scene's duration; return the wall time in s. Raise SolverFailed on failure."""

    @abstractmethod
    def read_results(self, run_dir: Path) -> DemResult:
        """Read back what the run wrote; raise ResultReadError when it is incomplete."""
