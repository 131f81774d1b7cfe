"""The LIGGGHTS side of a coupled run: one process that owns a LIGGGHTS instance.

    python -m orchestrator.dem.liggghts.worker RUN_DIR --exchange DIR --steps-per-exchange K
        --exchanges N --coupler-pid PID [--timeout S] [--deck FILE] [--first-exchange N0]
        [--checkpoint-every M] [--mpi]

It computes the particles' half of the exchange itself (``orchestrator.coupling.particle_side``:
void fraction, drag, the per-cell sums and a census of the particles for the watchdog), so
that what it exchanges with the coupler grows with the cells, not with the particles. With
``--mpi`` it runs as one rank of ``mpirun -np P``: LIGGGHTS opens on MPI_COMM_WORLD (mpi4py);
each rank does that work for its own particles, the per-cell sums are reduced over the ranks,
rank 0 alone reads and writes the exchange and broadcasts the gas velocity and every decision
(go on, stop, fail), so that all ranks take the same path; MPI is finalised at exit (mpi4py),
or the job aborted on an unexpected error.

It reads the run's deck (which has no run command) and the coupler's ``worker.json`` (the
scene, the speed bound), waits for the gas's initial velocity and answers with the first
feed, then for each fluid step: the drag on its particles (from the new gas velocity in the
sequential schedule, from the previous one at once in the concurrent schedule, the gas
solving meanwhile), K DEM steps, the part of the answer that needs no gas velocity (the census,
the void fraction: in the concurrent schedule before it waits for the gas), and the answer
(``orchestrator.dem.liggghts.exchange``). A
restart reads a deck that continues from a restart file and starts counting at fluid step N0.
Every M fluid steps and after the last one it writes the LIGGGHTS restart file
``dem-<n>.restart`` (before the answer of that step, so the file is complete when the coupler
sees the answer) for the coupler's checkpoint. It stops cleanly on the coupler's stop file,
and exits with a message in log.liggghts when the coupler is gone. A drag that is not finite
is not applied: the answer reports it and the coupler stops the run. On any exit it writes
``timings.liggghts.json``: where its fluid steps went (waiting, reading, the drag, LIGGGHTS'
own steps, the particle side's work, writing the answer).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path

import numpy as np

from ...coupling.particle_side import ParticleSide, StepReply
from ...runtime.exchange.timings import StepTimings
from ...inputs.mesh import block_mesh
from ...runtime.heap import keep_freed_memory
from ...runtime.process import pid_alive
from ...rundir.cadence import Cadence
from ...rundir.layout import RunDir
from ...scene import scene_from_dict
from .deck import DECK_FILE
from .exchange import DemExchange, restart_file_name
from .library import LiggghtsLibrary
from .ranks import SerialRanks, world

EXIT_PEER_GONE = 3
EXIT_INVARIANT = 4

GO, STOP, DEAD, TIMEOUT = 0, 1, 2, 3
OUTCOMES = {"ready": GO, "stop": STOP, "dead": DEAD, "timeout": TIMEOUT}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="orchestrator.dem.liggghts.worker")
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--exchange", type=Path, required=True)
    ap.add_argument("--steps-per-exchange", type=int, required=True)
    ap.add_argument("--exchanges", type=int, required=True)
    ap.add_argument("--coupler-pid", type=int, required=True)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--thermo-every", type=int, default=0, help="DEM steps between log lines (0: every exchange)")
    ap.add_argument("--deck", type=Path, default=Path(DECK_FILE))
    ap.add_argument("--first-exchange", type=int, default=0, help="fluid step of the initial state (a restart)")
    ap.add_argument("--checkpoint-every", type=int, default=0, help="fluid steps between restart files (0: after the last only; -1: never)")
    ap.add_argument("--mpi", action="store_true", help="one rank of mpirun: LIGGGHTS on MPI_COMM_WORLD")
    args = ap.parse_args(argv)

    keep_freed_memory()
    ranks = world(args.mpi)
    os.chdir(args.run_dir)
    ex = DemExchange(args.exchange, side="dem")
    prof = StepTimings("liggghts")
    if ranks.root:
        ex.open_bells()
    try:
        return _run(args, ex, prof, ranks)
    except Exception:
        if ranks.size == 1:
            raise
        traceback.print_exc()
        sys.stderr.flush()
        ranks.abort(1)  # the other ranks would wait for this one forever
        raise
    finally:
        if ranks.root:
            if ex.inbox is not None:
                prof.wake = ex.bell_stats()
            ex.close()
            try:
                prof.write(Path("."))
            except OSError as exc:
                print(f"LIGGGHTS worker: cannot write its timings: {exc}", file=sys.stderr, flush=True)


def _run(args: argparse.Namespace, ex: DemExchange, prof: StepTimings, ranks: SerialRanks) -> int:
    return CoupledWorker(args, ex, prof, ranks).run()


class CoupledWorker:
    """LIGGGHTS stepped by the coupler: the deck loaded, then per fluid step the gas velocity
    waited for, the drag applied, the DEM steps run and the reply written (each step a method)."""

    def __init__(self, args: argparse.Namespace, ex: DemExchange, prof: StepTimings, ranks: SerialRanks):
        self.args, self.ex, self.prof, self.ranks = args, ex, prof, ranks
        self.lmp = LiggghtsLibrary(log_file=RunDir(".").log("liggghts"), comm=ranks.handle())  # the run dir is the cwd
        self.k = args.steps_per_exchange
        self.every = args.thermo_every or self.k

    def run(self) -> int:
        """Load the deck, check the ids, then every fluid step of the segment in the scene's schedule."""
        args, lmp = self.args, self.lmp
        lmp.file(args.deck)
        lmp.command("run 0 post no")
        n0 = lmp.natoms
        self.dt = lmp.dt_s
        if not _ids_one_to_n(self.ranks, lmp.ids(), n0):
            return self.fail(EXIT_INVARIANT, f"particle ids must be 1..{n0} (the deck's data file numbers them so)")
        self.set_up()
        outcome, u = self.gas(args.first_exchange)
        if outcome != GO:
            return self.ended(outcome, args.first_exchange + 1)
        self.reply(args.first_exchange, u, self.observe())
        for n in range(args.first_exchange + 1, args.exchanges + 1):
            outcome, u, seen = self.step(n, u)
            if outcome != GO:
                return self.ended(outcome, n)
            self.reply(n, u, seen)
            self.prof.steps += 1
        lmp.set_logging(True)
        lmp.command(f'print "sandstorm coupled worker: finished {args.exchanges} fluid steps"')
        lmp.close()
        return 0

    def set_up(self) -> None:
        """The scene and the speed bound from the coupler's set-up file, the particle side and the cadence."""
        setup = self.ranks.bcast_object(self.ex.read_setup() if self.ranks.root else None)
        scene = scene_from_dict(setup["scene"])
        mesh = block_mesh(scene)
        self.side = ParticleSide(scene, mesh, setup["speed_bound_m_s"], reduce=self.ranks.allreduce_sum,
                                 combine=self.ranks.combine_census)
        self.concurrent = scene.coupling.schedule == "concurrent"
        self.cells = mesh.n_cells
        self.cadence = Cadence(last=self.args.exchanges, output_every=scene.fluid_steps_per_output,
                               thermo_every=scene.fluid_steps_per_thermo,
                               checkpoint_every=self.args.checkpoint_every, dem_steps=self.k)

    def step(self, n: int, u: np.ndarray) -> tuple:
        """Fluid step n: (outcome, the gas velocity of step n, what the reply needs of the state)."""
        if self.concurrent:  # the drag from the gas velocity the feed was prepared with; the gas solves meanwhile
            if self.drag(n, u):
                self.advance(n)
            seen = self.observe()  # while the gas may still be solving
            outcome, u = self.gas(n)
            return outcome, u, seen
        outcome, u = self.gas(n)
        if outcome != GO:
            return outcome, u, None
        if self.drag(n, u):
            self.advance(n)
        return outcome, u, self.observe()

    def fail(self, code: int, message: str) -> int:
        self.lmp.set_logging(True)
        self.lmp.command(f'print "sandstorm coupled worker: {message}"')
        if self.ranks.root:
            print(f"LIGGGHTS worker: {message}", file=sys.stderr, flush=True)
        self.lmp.close()
        return code

    def gas(self, n: int):
        """Rank 0 waits for the gas velocity of step n; every rank gets it, or the outcome."""
        path = self.ex.to_dem(n)
        outcome = GO
        if self.ranks.root:
            with self.prof.phase("wait"):
                waited = self.ex.wait(path, self.args.timeout, lambda: pid_alive(self.args.coupler_pid),
                                      watch_stop=True)
            outcome = OUTCOMES[waited]
        outcome = self.ranks.decide(outcome)
        if outcome != GO:
            return outcome, None
        with self.prof.phase("read"):
            return GO, self.ranks.bcast_array(self.ex.read_gas(n, self.cells) if self.ranks.root else None,
                                              (self.cells, 3))

    def ended(self, outcome: int, n: int) -> int:
        if outcome == STOP:
            self.lmp.set_logging(True)
            self.lmp.command(f'print "sandstorm coupled worker: stop requested after fluid step {n - 1}"')
            self.lmp.close()
            return 0
        reason = ("the coupler process is gone" if outcome == DEAD
                  else f"no gas velocity within {self.args.timeout:g} s")
        return self.fail(EXIT_PEER_GONE, f"{reason} (waiting for {self.ex.to_dem(n).name})")

    def drag(self, n: int, u: np.ndarray) -> bool:
        """This rank's particles get the drag of step n; False on every rank if one is not finite."""
        with self.prof.phase("drag"):
            force = self.side.force(n, u)
            ok = self.ranks.all_true(self.side.forces_finite())
        if ok:
            with self.prof.phase("set_force"):
                self.lmp.external_force()[:, :] = force
        return ok

    def advance(self, n: int) -> None:
        """The DEM steps of fluid step n (logged on the thermo cadence), and its restart file when due."""
        start = self.lmp.timestep
        self.lmp.set_logging((start + self.k) // self.every != start // self.every)
        with self.prof.phase("solve"):
            self.lmp.command(f"run {self.k} pre no post no")
        if self.cadence.checkpoints(n):
            with self.prof.phase("restart_file"):
                self.lmp.command(f"write_restart {restart_file_name(n)}")

    def observe(self) -> tuple:
        """What the reply needs of the state now that needs no gas velocity: the state (read-only
        views of LIGGGHTS' arrays, used before its next run), its census, the drag just received
        per cell, its void fraction."""
        with self.prof.phase("particle_side"):
            lmp = self.lmp
            ids, x, v = lmp.ids(), lmp.per_atom("x", writable=False), lmp.per_atom("v", writable=False)
            return x, v, self.side.census(ids, x, v), self.side.force_cells(), self.side.voids(x)

    def reply(self, n: int, u: np.ndarray, seen: tuple) -> None:
        """The census of the state, the drag just received and the next feed, to the coupler."""
        x, v, census, force_cells, voids = seen
        with self.prof.phase("particle_side"):
            feed = self.side.prepare(x, v, u, voids)
        with self.prof.phase("write"):
            if self.ranks.root:
                self.ex.write_reply(StepReply(n, feed, force_cells, census), time=self.lmp.timestep * self.dt)


def _ids_one_to_n(ranks: SerialRanks, ids: np.ndarray, n: int) -> bool:
    """True on every rank when the ranks' ids together are 1..n, each once."""
    in_range = bool(ids.size == 0 or (ids.min() >= 1 and ids.max() <= n))
    flags = ranks.gather((in_range, int(ids.size)))
    ok = 1
    if ranks.root:
        ok = int(all(f[0] for f in flags) and sum(f[1] for f in flags) == n)
    if not ranks.decide(ok):
        return False
    seen = ranks.gather_rows(ids, ids[:, None].astype(float), n)
    if ranks.root:
        ok = int(np.array_equal(seen[:, 0], np.arange(1, n + 1)))
    return bool(ranks.decide(ok))


if __name__ == "__main__":
    sys.exit(main())
