"""The reference DEM as the coupler's DEM peer: the engine advances in the coupler's process.

It writes the same outputs as a standalone reference run (``log.reference`` in the format
of :mod:`.thermo`, the snapshots of ``ReferenceDem.write_snapshot`` at the steps of
:mod:`.cadence`); its checkpoint is the engine's whole
state, so a restarted run repeats the uninterrupted one bit for bit.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ...errors import SolverFailed
from ...rundir.cadence import Cadence
from ...rundir.layout import RunDir
from ...scene import Scene
from . import thermo
from .engine import SOLVER_LABEL
from .solver import CHECKPOINT_FILE, ReferenceDem


class ReferencePeer:
    """The in-house DEM in this process, writing the same outputs as the LIGGGHTS deck."""

    name = "reference"
    label = SOLVER_LABEL
    pid = None
    """No process of its own."""

    def __init__(self, scene: Scene, run_dir: Path, exchange_dir: Path | None = None):
        """``exchange_dir`` is unused: this DEM runs in the coupler's process."""
        self.scene = scene
        self.run_dir = Path(run_dir)
        self.solver = ReferenceDem(scene)
        self.engine = None
        self.cadence = Cadence.dem(scene)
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
        self._t0 = time.perf_counter()
        if restore is None:
            self.engine = self.solver.create_engine()
            self._log.write(thermo.header(self.scene, self.engine))
            self._outputs(0)
        else:
            self.engine = self.solver.restored_engine(restore)
            expected = first_step * self.k
            if self.engine.step_count != expected:
                raise SolverFailed(self.label, f"checkpoint holds DEM step {self.engine.step_count},"
                                   f" fluid step {first_step} needs {expected}", run_dir=self.run_dir)
            self._log.write(thermo.header(self.scene, self.engine))
        self.ids = np.arange(1, self.engine.n + 1)
        return self.ids, self.engine.positions(), self.engine.velocities()

    def save_checkpoint(self, step: int, directory: Path) -> None:
        """The engine's whole state (positions, spins, contact histories, neighbour lists)."""
        self.engine.save_state(Path(directory) / CHECKPOINT_FILE)

    def _outputs(self, step: int) -> None:
        if self.cadence.thermo(step):
            self._log.write(thermo.line(self.engine, time.perf_counter() - self._t0))
            self._log.flush()
        if self.cadence.outputs(step):
            self.solver.write_snapshot(self.run_dir, self.engine)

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
        for stop in self.cadence.stops(start, start + self.k):
            e.step(stop - e.step_count)
            self._outputs(stop)
        e.check()
        return e.positions(), e.velocities()

    def stop(self, timeout_s: float = 30.0) -> None:
        """Nothing runs apart from this process: close the log."""
        self.close()

    def close(self) -> None:
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None
