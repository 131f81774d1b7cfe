"""The reference DEM as a :class:`DemSolver`: same run directory layout as LIGGGHTS.

``write_input`` writes ``reference.json`` (the resolved numbers the run uses),
``execute`` runs the scene in this process and writes ``log.reference`` (:mod:`.thermo`),
``post/particles_<step>.vtp`` every output interval from step 0 (``orchestrator.rundir.cadence``), ``post/contacts_<step>.txt`` when the scene asks for
contacts; ``read_results`` checks the snapshots and writes ``particles.pvd``. A checkpoint
(the engine's whole state, ``dem.pkl``) is saved every ``output.checkpoint_interval_s`` and at
the end; ``execute(..., restore=checkpoint)`` continues from one, bit for bit.

A particle leaving through a non-periodic boundary, or a non-finite value, raises
:class:`SolverFailed` naming the step, the particle and the quantity.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

from ...rundir import checkpoint
from ...rundir.cadence import Cadence
from ...errors import SolverFailed
from ...output.contacts import write_contacts
from ...output.particles import write_particles
from ...initial.placement import InitialState, initial_state, particle_total
from ...rundir.layout import RunDir
from ...scene import Scene
from ..base import DemResult, DemSolver, ProgressCallback
from ..results import collect_results
from . import thermo
from .engine import SOLVER_LABEL, SPHERE_INERTIA_FACTOR, ReferenceEngine

INPUT_FILE = "reference.json"
CHECKPOINT_FILE = "dem.pkl"


class ReferenceDem(DemSolver):
    """Vectorised NumPy soft-sphere DEM with the LIGGGHTS deck's contact laws."""

    name = "reference"
    label = SOLVER_LABEL

    def __init__(self, scene: Scene, state: Optional[InitialState] = None,
                 inertia_factor: float = SPHERE_INERTIA_FACTOR):
        super().__init__(scene)
        self._state = state
        self.inertia_factor = inertia_factor
        self.engine: Optional[ReferenceEngine] = None

    def create_engine(self) -> ReferenceEngine:
        """A fresh engine at t = 0 (for a coupler: set ``external_force``, call ``step(n)``)."""
        state = self._state if self._state is not None else initial_state(self.scene)
        return ReferenceEngine(self.scene, state, inertia_factor=self.inertia_factor)

    def input_record(self) -> dict:
        s = self.scene
        p = s.particles
        dt = s.time.dem_dt_s
        return {
            "solver": self.name,
            "scene": s.name,
            "particles": particle_total(s),
            "mobile_particles_in_scene": p.count,
            "dimension": s.domain.dimension,
            "dt_s": dt,
            "steps": s.time.steps,
            "particle_output_every_steps": s.dem_steps_per_output,
            "thermo_every_steps": s.dem_steps_per_thermo,
            "mass_kg": p.mass_kg,
            "inertia_kg_m2": self.inertia_factor * p.mass_kg * p.radius_m**2,
            "contact_law": s.contact.law,
            "contacts_output": s.output.contacts,
        }

    def input_files(self) -> dict[str, str]:
        return {INPUT_FILE: json.dumps(self.input_record(), indent=2) + "\n"}

    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None,
                restore: Optional[Path] = None) -> float:
        run_dir = Path(run_dir)
        RunDir(run_dir).post.mkdir(parents=True, exist_ok=True)
        total = self.scene.time.steps
        cadence = Cadence.dem(self.scene)
        log_path = RunDir(run_dir).log(self.name)
        t0 = time.perf_counter()
        with open(log_path, "w", buffering=1) as log:
            try:
                eng = self.create_engine() if restore is None else self.restored_engine(restore)
                self.engine = eng
                start = eng.step_count
                log.write(thermo.header(self.scene, eng))
                if restore is None:
                    log.write(thermo.line(eng, time.perf_counter() - t0))
                    self.write_snapshot(run_dir, eng)
                report_every = max(1, min(cadence.thermo_every, cadence.output_every, max(total // 200, 1)))
                for stop in cadence.stops(start, total, report_every, cadence.checkpoint_every):
                    eng.step(stop - eng.step_count)
                    if cadence.thermo(stop) or stop == total:
                        eng.check()
                        log.write(thermo.line(eng, time.perf_counter() - t0))
                    if cadence.outputs(stop):
                        self.write_snapshot(run_dir, eng)
                    if cadence.checkpoints(stop):
                        self.save_checkpoint(run_dir, eng)
                    if progress:
                        progress(stop, total)
            except SolverFailed as exc:
                log.write(f"ERROR: {exc.reason}\n")
                log.flush()
                raise SolverFailed(SOLVER_LABEL, exc.reason, run_dir=run_dir, log_file=log_path) from None
            wall = time.perf_counter() - t0
            log.write(f"Loop time of {wall:.6g} s for {total - start} steps with {eng.n} atoms;"
                      f" {eng.rebuilds} neighbour list builds\n")
        self._last_wall = wall
        self._rebuilds = eng.rebuilds
        return wall

    def restored_engine(self, directory: Path) -> ReferenceEngine:
        """The engine of a checkpoint (``orchestrator.rundir.checkpoint``), continuing bit for bit."""
        return ReferenceEngine.load_state(self.scene, Path(directory) / CHECKPOINT_FILE)

    def save_checkpoint(self, run_dir: Path, eng: ReferenceEngine) -> None:
        """Commit a checkpoint of the engine now (its whole state)."""
        info = checkpoint.CheckpointInfo.dry(self.scene, self.name, eng.step_count)
        checkpoint.save(run_dir, info, lambda staging: eng.save_state(staging / CHECKPOINT_FILE))

    def read_results(self, run_dir: Path) -> DemResult:
        extra = {"reference_inertia_factor": self.inertia_factor}
        if getattr(self, "_rebuilds", None) is not None:
            extra["neighbour_list_builds"] = self._rebuilds
        return collect_results(self.scene, Path(run_dir), self.name, extra=extra)

    def write_snapshot(self, run_dir: Path, eng: ReferenceEngine) -> None:
        """``post/particles_<step>.vtp`` (and ``post/contacts_<step>.txt`` when asked) of the engine now."""
        post = RunDir(run_dir).post
        write_particles(post / f"particles_{eng.step_count}.vtp", eng.particle_frame())
        if self.scene.output.contacts:
            write_contacts(post / f"contacts_{eng.step_count}.txt", eng.contact_frame(), self._box())

    def _box(self) -> tuple[tuple[float, float], ...]:
        dom = self.scene.domain
        d = self.scene.particles.diameter_m
        z = (-d, d) if dom.dimension == "2d" else (0.0, self.scene.depth_m)
        return ((0.0, dom.length_x_m), (0.0, dom.height_y_m), z)
