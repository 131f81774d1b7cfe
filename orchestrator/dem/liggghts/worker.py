"""The LIGGGHTS side of a coupled run: one process that owns a LIGGGHTS instance.

    python -m orchestrator.dem.liggghts.worker RUN_DIR --exchange DIR --steps-per-exchange K
        --exchanges N --coupler-pid PID [--timeout S] [--deck FILE] [--first-exchange N0]
        [--checkpoint-every M] [--mpi]

With ``--mpi`` it runs as one rank of ``mpirun -np P``: LIGGGHTS opens on MPI_COMM_WORLD
(mpi4py), rank 0 alone reads and writes the exchange, gathers the positions and velocities in
id order and broadcasts the forces and every decision (go on, stop, fail), so that all ranks
take the same path; MPI is finalised at exit (mpi4py), or the job aborted on an unexpected error.

It reads the run's deck (which has no run command), writes the initial state, then for
each fluid step waits for the coupler's forces, sets them, advances K DEM steps and writes
the new state. A restart reads a deck that continues from a restart file and starts
counting at fluid step N0. Every M fluid steps and after the last one it writes the
LIGGGHTS restart file ``dem-<n>.restart`` (before the state of that step, so the file is
complete when the coupler sees the state) for the coupler's checkpoint. It stops cleanly on
the coupler's stop file, and exits with a message in log.liggghts when the coupler is gone, a
particle is lost or a value is not finite. On any exit it writes ``profile.liggghts.json``:
where its fluid steps went (waiting, reading, setting the drag, LIGGGHTS' own steps, taking
positions and velocities, writing the state).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from pathlib import Path

import numpy as np

from ...exchange.profile import StepProfile
from ...process import pid_alive
from ...rundir import RunDir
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

    def state(step: int) -> None:
        with prof.phase("extract"):
            rows = np.hstack([lmp.per_atom("x"), lmp.per_atom("v")])
            xv = ranks.gather_rows(lmp.ids(), rows, n0)
            bad = 0
            if ranks.root:
                finite = np.isfinite(xv).all(1)
                bad = 0 if finite.all() else int(np.nonzero(~finite)[0][0]) + 1
            bad = ranks.decide(bad)
            if bad:
                raise FloatingPointError(f"particle {bad} has a non-finite position or velocity at DEM step {lmp.timestep}")
        with prof.phase("write"):
            if ranks.root:
                ex.write_state(step, sorted_ids, xv[:, :3], xv[:, 3:], time=lmp.timestep * dt)

    if not _ids_one_to_n(ranks, lmp.ids(), n0):
        return fail(EXIT_INVARIANT, f"particle ids must be 1..{n0} (the deck's data file numbers them so)")
    sorted_ids = np.arange(1, n0 + 1)
    try:
        state(args.first_exchange)
    except FloatingPointError as exc:
        return fail(EXIT_INVARIANT, str(exc))
    every = args.thermo_every or k
    ck = args.checkpoint_every
    for n in range(args.first_exchange + 1, args.exchanges + 1):
        path = ex.to_dem(n)
        outcome = GO
        if ranks.root:
            with prof.phase("wait"):
                waited = ex.wait(path, args.timeout, lambda: pid_alive(args.coupler_pid) and not ex.stop_file.exists())
            outcome = STOP if ex.stop_file.exists() and not path.exists() else OUTCOMES[waited]
        outcome = ranks.decide(outcome)
        if outcome == STOP:
            lmp.set_logging(True)
            lmp.command(f'print "sandstorm coupled worker: stop requested after fluid step {n - 1}"')
            lmp.close()
            return 0
        if outcome != GO:
            reason = "the coupler process is gone" if outcome == DEAD else f"no forces within {args.timeout:g} s"
            return fail(EXIT_PEER_GONE, f"{reason} (waiting for {path.name})")
        with prof.phase("read"):
            force = ranks.bcast_array(ex.read_forces(n, n0) if ranks.root else None, (n0, 3))
        with prof.phase("set_force"):
            ids = lmp.ids()
            ext = lmp.external_force()
            ext[:, :] = force[ids - 1]
        start = lmp.timestep
        lmp.set_logging((start + k) // every != start // every)
        with prof.phase("solve"):
            lmp.command(f"run {k} pre no post no")
        if lmp.natoms != n0:
            return fail(EXIT_INVARIANT, f"particles lost: {n0} at start, {lmp.natoms} after DEM step {lmp.timestep}")
        if ck >= 0 and (n == args.exchanges or (ck and n % ck == 0)):
            with prof.phase("restart_file"):
                lmp.command(f"write_restart {restart_file_name(n)}")
        try:
            state(n)
        except FloatingPointError as exc:
            return fail(EXIT_INVARIANT, str(exc))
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
