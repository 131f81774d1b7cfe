"""The DEM side of the coupler: the same three calls for LIGGGHTS and the reference DEM.

``start()`` returns the initial (ids, x, v); ``advance(n, force)`` holds ``force`` for one
fluid step's DEM steps and returns the new (x, v); ``stop()`` ends cleanly.
``save_checkpoint(n, directory)`` puts the DEM's state after fluid step n into a checkpoint
being built; ``start(..., restore=directory)`` continues from one. LIGGGHTS runs
in its own process (``liggghts_worker``) behind file exchange; the reference DEM runs in
this process and writes the same snapshots.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

from ..dem.liggghts.deck import render_deck
from ..errors import SolverFailed, last_lines
from ..output.contacts import write_contacts
from ..output.particles import write_particles
from ..placement import particle_total
from ..process import ManagedProcess, exit_text
from ..rundir import RunDir
from ..scene import Scene
from .dem_exchange import DemExchange, restart_file_name

WORKER_LOG = "log.liggghts-worker"
RESTART_DECK = "in.liggghts-restart"
LIGGGHTS_CHECKPOINT = "dem.restart"
REFERENCE_CHECKPOINT = "dem.pkl"


class LiggghtsPeer:
    name = "liggghts"

    def __init__(self, scene: Scene, run_dir: Path, timeout_s: float = 120.0):
        self.scene = scene
        self.run_dir = Path(run_dir)
        self.timeout_s = timeout_s
        self.exchange = DemExchange(RunDir(self.run_dir).dem_exchange)
        self.proc: ManagedProcess | None = None
        self.n = particle_total(scene)
        self.timing = {"write_s": 0.0, "wait_s": 0.0, "read_s": 0.0}

    def write_input(self) -> None:
        from ..dem.liggghts.runner import LiggghtsSolver

        LiggghtsSolver(self.scene).write_input(self.run_dir)

    def start(self, first_step: int = 0, last_step: int | None = None, checkpoint_every: int = 0,
              restore: Path | None = None):
        self.exchange.prepare()
        c = self.scene.coupling
        fluid_steps = last_step if last_step is not None else self.scene.fluid_steps
        argv = [
            sys.executable, "-m", "orchestrator.coupling.liggghts_worker", str(self.run_dir.resolve()),
            "--exchange", str(self.exchange.dir.resolve()),
            "--steps-per-exchange", str(c.dem_steps_per_fluid_step),
            "--exchanges", str(fluid_steps),
            "--coupler-pid", str(os.getpid()),
            "--timeout", f"{self.timeout_s:g}",
            "--thermo-every", str(self.scene.dem_steps_per_thermo),
            "--first-exchange", str(first_step),
            "--checkpoint-every", str(checkpoint_every),
        ]
        if restore is not None:
            rel = os.path.relpath(Path(restore) / LIGGGHTS_CHECKPOINT, self.run_dir)
            (self.run_dir / RESTART_DECK).write_text(render_deck(self.scene, restart_file=rel))
            argv += ["--deck", RESTART_DECK]
        self._log = open(self.run_dir / WORKER_LOG, "wb")
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(Path(__file__).resolve().parents[2]),
                                                          env.get("PYTHONPATH")]))
        self.proc = ManagedProcess(argv, cwd=self.run_dir, stdout=self._log, env=env, name="LIGGGHTS worker")
        self.command = argv
        ids, x, v, _ = self._receive(first_step)
        self.ids = ids
        return ids, x, v

    def save_checkpoint(self, step: int, directory: Path) -> None:
        """Move the worker's restart file of fluid step ``step`` into the checkpoint being built."""
        src = self.run_dir / restart_file_name(step)
        if not src.is_file():
            raise SolverFailed("LIGGGHTS", f"no restart file {src.name} after fluid step {step}",
                               command=self.command, run_dir=self.run_dir, log_file=self.run_dir / "log.liggghts")
        os.replace(src, Path(directory) / LIGGGHTS_CHECKPOINT)

    def _alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def _receive(self, step: int):
        path = self.exchange.from_dem(step)
        t0 = time.perf_counter()
        outcome = self.exchange.wait(path, self.timeout_s, self._alive)
        t1 = time.perf_counter()
        if outcome != "ready":
            rc = self.proc.poll() if self.proc else None
            t = step * self.scene.coupling.fluid_dt_s
            reason = (f"the LIGGGHTS worker (pid {self.proc.pid}) {exit_text(rc)} during fluid step {step}"
                      f" (t = {t:.6g} s)" if outcome == "dead"
                      else f"no state for fluid step {step} (t = {t:.6g} s) within {self.timeout_s:g} s")
            if self._log is not None:
                self._log.flush()
            worker_tail = last_lines(self.run_dir / WORKER_LOG, 6)
            if worker_tail:
                reason += "\n  last lines of " + WORKER_LOG + ":\n" + "\n".join("    " + ln for ln in worker_tail)
            raise SolverFailed("LIGGGHTS", reason, command=self.command, run_dir=self.run_dir,
                               log_file=self.run_dir / "log.liggghts")
        out = self.exchange.read_state(step, self.n)
        self.timing["wait_s"] += t1 - t0
        self.timing["read_s"] += time.perf_counter() - t1
        return out

    def send(self, step: int, force: np.ndarray) -> None:
        """Hand the forces of fluid step ``step`` to the worker, which starts advancing at once."""
        t0 = time.perf_counter()
        self.exchange.write_forces(step, force, time=step * self.scene.coupling.fluid_dt_s)
        self.timing["write_s"] += time.perf_counter() - t0

    def receive(self, step: int):
        _, x, v, _ = self._receive(step)
        return x, v

    def advance(self, step: int, force: np.ndarray):
        self.send(step, force)
        return self.receive(step)

    def stop(self, timeout_s: float = 30.0) -> None:
        """Ask the worker to stop (stop file), wait up to ``timeout_s``, then end it for sure."""
        if self.proc is None:
            return
        if self.proc.poll() is None:
            (self.exchange.dir / ".stop.tmp").write_text("stop\n")
            os.replace(self.exchange.dir / ".stop.tmp", self.exchange.stop_file)
            try:
                self.proc.wait(timeout_s)
            except Exception:
                pass
        self.close()

    def close(self) -> None:
        if self.proc is not None:
            self.proc.stop()
            self.proc = None
        if getattr(self, "_log", None) is not None:
            self._log.close()
            self._log = None


class ReferencePeer:
    """The in-house DEM in this process, writing the same outputs as the LIGGGHTS deck."""

    name = "reference"

    def __init__(self, scene: Scene, run_dir: Path):
        from ..dem.reference.solver import ReferenceDem

        self.scene = scene
        self.run_dir = Path(run_dir)
        self.solver = ReferenceDem(scene)
        self.engine = None
        self.dump_every = scene.dem_steps_per_output
        self.thermo_every = scene.dem_steps_per_thermo
        self.k = scene.coupling.dem_steps_per_fluid_step
        self.timing = {"write_s": 0.0, "wait_s": 0.0, "read_s": 0.0}

    def write_input(self) -> None:
        self.solver.write_input(self.run_dir)

    def start(self, first_step: int = 0, last_step: int | None = None, checkpoint_every: int = 0,
              restore: Path | None = None):
        from ..dem.reference.engine import ReferenceEngine

        self._log = open(self.run_dir / "log.reference", "w")
        self._log.write("step atoms ke rke\n")
        if restore is None:
            self.engine = self.solver.create_engine()
            self._outputs(0)
        else:
            self.engine = ReferenceEngine.load_state(self.scene, Path(restore) / REFERENCE_CHECKPOINT)
            expected = first_step * self.k
            if self.engine.step_count != expected:
                raise SolverFailed("reference DEM", f"checkpoint holds DEM step {self.engine.step_count},"
                                   f" fluid step {first_step} needs {expected}", run_dir=self.run_dir)
        self.ids = np.arange(1, self.engine.n + 1)
        return self.ids, self.engine.positions(), self.engine.velocities()

    def save_checkpoint(self, step: int, directory: Path) -> None:
        """The engine's whole state (positions, spins, contact histories, neighbour lists)."""
        self.engine.save_state(Path(directory) / REFERENCE_CHECKPOINT)

    def _outputs(self, step: int) -> None:
        e = self.engine
        if step % self.thermo_every == 0:
            ke, rke = e.kinetic_energy()
            self._log.write(f"{step} {e.n} {ke:.8e} {rke:.8e}\n")
            self._log.flush()
        if step % self.dump_every == 0:
            post = RunDir(self.run_dir).post
            write_particles(post / f"particles_{step}.vtp", e.particle_frame())
            if self.scene.output.contacts:
                write_contacts(post / f"contacts_{step}.txt", e.contact_frame(), self.solver._box())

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

    def stop(self) -> None:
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


def make_peer(dem: str, scene: Scene, run_dir: Path):
    if dem == "liggghts":
        return LiggghtsPeer(scene, run_dir)
    if dem == "reference":
        return ReferencePeer(scene, run_dir)
    raise ValueError(f"--dem {dem!r} unknown; allowed: liggghts, reference")
