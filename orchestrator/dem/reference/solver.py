"""The reference DEM as a :class:`DemSolver`: same run directory layout as LIGGGHTS.

``write_input`` writes ``reference.json`` (the resolved numbers the run uses),
``execute`` runs the scene in this process and writes ``log.reference`` (thermo lines
``step atoms ke rke cpu`` like the LIGGGHTS log), ``post/particles_<step>.vtp`` every
output interval from step 0, ``post/contacts_<step>.txt`` when the scene asks for
contacts; ``read_results`` checks the snapshots and writes ``particles.pvd``.

A particle leaving through a non-periodic boundary, or a non-finite value, raises
:class:`SolverFailed` naming the step, the particle and the quantity.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

from ...errors import SolverFailed
from ...output.contacts import write_contacts
from ...output.particles import write_particles
from ...placement import InitialState, initial_state, particle_total
from ...rundir import RunDir
from ...scene import Scene
from ..base import DemResult, DemSolver, ProgressCallback
from ..results import collect_results
from .engine import SOLVER_LABEL, SPHERE_INERTIA_FACTOR, ReferenceEngine

INPUT_FILE = "reference.json"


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

    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None) -> float:
        run_dir = Path(run_dir)
        RunDir(run_dir).post.mkdir(parents=True, exist_ok=True)
        s = self.scene
        dt = s.time.dem_dt_s
        total = s.time.steps
        dump_every = s.dem_steps_per_output
        thermo_every = s.dem_steps_per_thermo
        log_path = RunDir(run_dir).log(self.name)
        t0 = time.perf_counter()
        with open(log_path, "w", buffering=1) as log:
            log.write(f"reference DEM (NumPy) for scene '{s.name}': {particle_total(s)} particles,"
                      f" {s.domain.dimension}, {s.contact.law}, dt = {dt:g} s, {total} steps\n")
            try:
                eng = self.create_engine()
            except SolverFailed as exc:
                raise SolverFailed(SOLVER_LABEL, exc.reason, run_dir=run_dir, log_file=log_path) from None
            self.engine = eng
            log.write(f"frozen particles: {int((~eng.mobile).sum())}; neighbour skin {eng.skin:g} m;"
                      f" inertia {eng.inertia:.6g} kg m2\n")
            log.write("Step Atoms KinEng RotKinEng CPU\n")

            def thermo():
                ke, rke = eng.kinetic_energy()
                log.write(f"{eng.step_count} {eng.n} {ke:.8g} {rke:.8g} {time.perf_counter() - t0:.6g}\n")

            thermo()
            self.write_snapshot(run_dir, eng)
            report_every = max(1, min(thermo_every, dump_every, max(total // 200, 1)))
            try:
                while eng.step_count < total:
                    cur = eng.step_count
                    nxt = min(total, _next_multiple(cur, dump_every), _next_multiple(cur, thermo_every),
                              _next_multiple(cur, report_every))
                    eng.step(nxt - cur)
                    if eng.step_count % thermo_every == 0 or eng.step_count == total:
                        eng.check()
                        thermo()
                    if eng.step_count % dump_every == 0:
                        self.write_snapshot(run_dir, eng)
                    if progress:
                        progress(eng.step_count, total)
            except SolverFailed as exc:
                log.write(f"ERROR: {exc.reason}\n")
                log.flush()
                raise SolverFailed(SOLVER_LABEL, exc.reason, run_dir=run_dir, log_file=log_path) from None
            wall = time.perf_counter() - t0
            log.write(f"Loop time of {wall:.6g} s for {total} steps with {eng.n} atoms;"
                      f" {eng.rebuilds} neighbour list builds\n")
        self._last_wall = wall
        self._rebuilds = eng.rebuilds
        return wall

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


def _next_multiple(cur: int, every: int) -> int:
    return (cur // every + 1) * every
