"""The reference DEM as the coupler's DEM peer: the engine advances in the coupler's process.

It writes the same outputs as the LIGGGHTS deck (``log.reference``, the snapshots of
``ReferenceDem.write_snapshot`` at the same steps); its checkpoint is the engine's whole
state, so a restarted run repeats the uninterrupted one bit for bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import SolverFailed
from ...rundir import RunDir
from ...scene import Scene
from .engine import SOLVER_LABEL, ReferenceEngine
from .solver import ReferenceDem

CHECKPOINT_FILE = "dem.pkl"


class ReferencePeer:
    """The in-house DEM in this process, writing the same outputs as the LIGGGHTS deck."""

    name = "reference"
    label = SOLVER_LABEL
    pid = None
    """No process of its own."""

    def __init__(self, scene: Scene, run_dir: Path):
        self.scene = scene
        self.run_dir = Path(run_dir)
        self.solver = ReferenceDem(scene)
        self.engine = None
        self.dump_every = scene.dem_steps_per_output
        self.thermo_every = scene.dem_steps_per_thermo
        self.k = scene.coupling.dem_steps_per_fluid_step
        self.timing = {"write_s": 0.0, "wait_s": 0.0, "read_s": 0.0}

    @property
    def log_file(self) -> Path:
        return RunDir(self.run_dir).log(self.name)

    def write_input(self) -> None:
        self.solver.write_input(self.run_dir)

    def start(self, first_step: int = 0, last_step: int | None = None, checkpoint_every: int = 0,
              restore: Path | None = None):
        self._log = open(self.log_file, "w")
        self._log.write("step atoms ke rke\n")
        if restore is None:
            self.engine = self.solver.create_engine()
            self._outputs(0)
        else:
            self.engine = ReferenceEngine.load_state(self.scene, Path(restore) / CHECKPOINT_FILE)
            expected = first_step * self.k
            if self.engine.step_count != expected:
                raise SolverFailed(self.label, f"checkpoint holds DEM step {self.engine.step_count},"
                                   f" fluid step {first_step} needs {expected}", run_dir=self.run_dir)
        self.ids = np.arange(1, self.engine.n + 1)
        return self.ids, self.engine.positions(), self.engine.velocities()

    def save_checkpoint(self, step: int, directory: Path) -> None:
        """The engine's whole state (positions, spins, contact histories, neighbour lists)."""
        self.engine.save_state(Path(directory) / CHECKPOINT_FILE)

    def _outputs(self, step: int) -> None:
        e = self.engine
        if step % self.thermo_every == 0:
            ke, rke = e.kinetic_energy()
            self._log.write(f"{step} {e.n} {ke:.8e} {rke:.8e}\n")
            self._log.flush()
        if step % self.dump_every == 0:
            self.solver.write_snapshot(self.run_dir, e)

    def send(self, step: int, force: np.ndarray) -> None:
        """Keep the forces; this DEM runs in the coupler's process, so it advances in receive()."""
        self._pending = (step, force)

    def receive(self, step: int):
        sent, force = self._pending
        assert sent == step, f"forces of fluid step {sent} held, step {step} asked for"
        return self.advance(step, force)

    def advance(self, step: int, force: np.ndarray):
        e = self.engine
        e.external_force = force
        start = e.step_count
        for boundary in _output_boundaries(start, start + self.k, self.dump_every, self.thermo_every):
            e.step(boundary - e.step_count)
            self._outputs(e.step_count)
        if e.step_count < start + self.k:
            e.step(start + self.k - e.step_count)
        e.check()
        return e.positions(), e.velocities()

    def stop(self, timeout_s: float = 30.0) -> None:
        """Nothing runs apart from this process: close the log."""
        self.close()

    def close(self) -> None:
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None


def _output_boundaries(start: int, end: int, *everies: int) -> list[int]:
    """Steps in (start, end] where some output falls, ascending."""
    out = set()
    for every in everies:
        first = (start // every + 1) * every
        out.update(range(first, end + 1, every))
    return sorted(out)


def _output_boundaries(start: int, end: int, *everies: int) -> list[int]:
    """Steps in (start, end] where some output falls, ascending."""
    out = set()
    for every in everies:
        first = (start // every + 1) * every
        out.update(range(first, end + 1, every))
    return sorted(out)
