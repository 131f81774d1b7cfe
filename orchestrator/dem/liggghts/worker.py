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
``profile.liggghts.json``: where its fluid steps went (waiting, reading, the drag, LIGGGHTS'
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
from ...runtime.exchange.profile import StepProfile
from ...gas.mesh import block_mesh
from ...runtime.heap import keep_freed_memory
from ...runtime.process import pid_alive
from ...rundir.layout import RunDir
from ...scene import scene_from_dict
from .deck import DECK_FILE
from .exchange import DemExchange, restart_file_name
from .library import LiggghtsLibrary
from .ranks import SerialRanks, world

EXIT_PEER_GONE = 3
EXIT_INVARIANT = 4

GO, STOP, DEAD, TIMEOUT = 0, 1, 2, 3
OUTCOMES = {"ready": GO, "dead": DEAD, "timeout": TIMEOUT}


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
    prof = StepProfile("liggghts")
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
                prof.wake = ex.inbox.stats()
            ex.close()
            try:
                prof.write(Path("."))
            except OSError as exc:
                print(f"LIGGGHTS worker: cannot write its profile: {exc}", file=sys.stderr, flush=True)


def _run(args: argparse.Namespace, ex: DemExchange, prof: StepProfile, ranks: SerialRanks) -> int:
    lmp = LiggghtsLibrary(log_file=RunDir(".").log("liggghts"), comm=ranks.handle())  # the run directory is the cwd

    def fail(code: int, message: str) -> int:
        lmp.set_logging(True)
        lmp.command(f'print "sandstorm coupled worker: {message}"')
        if ranks.root:
            print(f"LIGGGHTS worker: {message}", file=sys.stderr, flush=True)
        lmp.close()
        return code

    lmp.file(args.deck)
    lmp.command("run 0 post no")
    n0 = lmp.natoms
    dt = lmp.dt_s
    k = args.steps_per_exchange
    if not _ids_one_to_n(ranks, lmp.ids(), n0):
        return fail(EXIT_INVARIANT, f"particle ids must be 1..{n0} (the deck's data file numbers them so)")
    setup = ranks.bcast_object(ex.read_setup() if ranks.root else None)
    scene = scene_from_dict(setup["scene"])
    mesh = block_mesh(scene)
    side = ParticleSide(scene, mesh, setup["speed_bound_m_s"], reduce=ranks.allreduce_sum,
                        combine=ranks.combine_census)
    concurrent = scene.coupling.schedule == "concurrent"
    cells = mesh.n_cells
    every = args.thermo_every or k
    ck = args.checkpoint_every

    def gas(n: int):
        """Rank 0 waits for the gas velocity of step n; every rank gets it, or the outcome."""
        path = ex.to_dem(n)
        outcome = GO
        if ranks.root:
            with prof.phase("wait"):
                waited = ex.wait(path, args.timeout, lambda: pid_alive(args.coupler_pid) and not ex.stop_file.exists())
            outcome = STOP if ex.stop_file.exists() and not path.exists() else OUTCOMES[waited]
        outcome = ranks.decide(outcome)
        if outcome != GO:
            return outcome, None
        with prof.phase("read"):
            return GO, ranks.bcast_array(ex.read_gas(n, cells) if ranks.root else None, (cells, 3))

    def ended(outcome: int, n: int) -> int:
        if outcome == STOP:
            lmp.set_logging(True)
            lmp.command(f'print "sandstorm coupled worker: stop requested after fluid step {n - 1}"')
            lmp.close()
            return 0
        reason = "the coupler process is gone" if outcome == DEAD else f"no gas velocity within {args.timeout:g} s"
        return fail(EXIT_PEER_GONE, f"{reason} (waiting for {ex.to_dem(n).name})")

    def drag(n: int, u: np.ndarray) -> bool:
        """This rank's particles get the drag of step n; False on every rank if one is not finite."""
        with prof.phase("drag"):
            force = side.force(n, u)
            ok = ranks.all_true(side.forces_finite())
        if ok:
            with prof.phase("set_force"):
                lmp.external_force()[:, :] = force
        return ok

    def advance(n: int) -> None:
        start = lmp.timestep
        lmp.set_logging((start + k) // every != start // every)
        with prof.phase("solve"):
            lmp.command(f"run {k} pre no post no")
        if ck >= 0 and (n == args.exchanges or (ck and n % ck == 0)):
            with prof.phase("restart_file"):
                lmp.command(f"write_restart {restart_file_name(n)}")

    def observe() -> tuple:
        """What the reply needs of the state now that needs no gas velocity: the state (read-only
        views of LIGGGHTS' arrays, used before its next run), its census, the drag just received
        per cell, its void fraction."""
        with prof.phase("particle_side"):
            ids, x, v = lmp.ids(), lmp.per_atom("x", writable=False), lmp.per_atom("v", writable=False)
            return x, v, side.census(ids, x, v), side.force_cells(), side.voids(x)

    def reply(n: int, u: np.ndarray, seen: tuple) -> None:
        """The census of the state, the drag just received and the next feed, to the coupler."""
        x, v, census, force_cells, voids = seen
        with prof.phase("particle_side"):
            feed = side.prepare(x, v, u, voids)
        with prof.phase("write"):
            if ranks.root:
                ex.write_reply(StepReply(n, feed, force_cells, census), time=lmp.timestep * dt)

    outcome, u = gas(args.first_exchange)
    if outcome != GO:
        return ended(outcome, args.first_exchange + 1)
    reply(args.first_exchange, u, observe())
    for n in range(args.first_exchange + 1, args.exchanges + 1):
        if concurrent:  # the drag from the gas velocity the feed was prepared with; the gas solves meanwhile
            if drag(n, u):
                advance(n)
            seen = observe()  # while the gas may still be solving
            outcome, u = gas(n)
            if outcome != GO:
                return ended(outcome, n)
        else:
            outcome, u = gas(n)
            if outcome != GO:
                return ended(outcome, n)
            if drag(n, u):
                advance(n)
            seen = observe()
        reply(n, u, seen)
        prof.steps += 1
    lmp.set_logging(True)
    lmp.command(f'print "sandstorm coupled worker: finished {args.exchanges} fluid steps"')
    lmp.close()
    return 0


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
