"""The LIGGGHTS side of a coupled run: one process that owns a LIGGGHTS instance.

    python -m orchestrator.dem.liggghts.worker RUN_DIR --exchange DIR --steps-per-exchange K
        --exchanges N --coupler-pid PID [--timeout S] [--deck FILE] [--first-exchange N0]
        [--checkpoint-every M]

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
from pathlib import Path

import numpy as np

from ...exchange.profile import StepProfile
from ...process import pid_alive
from ...rundir import RunDir
from .deck import DECK_FILE
from .exchange import DemExchange, restart_file_name
from .library import LiggghtsLibrary

EXIT_PEER_GONE = 3
EXIT_INVARIANT = 4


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
    args = ap.parse_args(argv)

    os.chdir(args.run_dir)
    ex = DemExchange(args.exchange, side="dem")
    ex.open_bells()
    prof = StepProfile("liggghts")
    try:
        return _run(args, ex, prof)
    finally:
        if ex.inbox is not None:
            prof.wake = ex.inbox.stats()
        ex.close()
        try:
            prof.write(Path("."))
        except OSError as exc:
            print(f"LIGGGHTS worker: cannot write its profile: {exc}", file=sys.stderr, flush=True)


def _run(args: argparse.Namespace, ex: DemExchange, prof: StepProfile) -> int:
    lmp = LiggghtsLibrary(log_file=RunDir(".").log("liggghts"))  # the run directory is the cwd

    def fail(code: int, message: str) -> int:
        lmp.set_logging(True)
        lmp.command(f'print "sandstorm coupled worker: {message}"')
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
            # ids are 1..n: the row of each id is a scatter (O(n)), not a sort
            order = np.empty(n0, dtype=np.intp)
            order[lmp.ids() - 1] = local_rows
            x = lmp.per_atom("x")[order]
            v = lmp.per_atom("v")[order]
            if not (np.isfinite(x).all() and np.isfinite(v).all()):
                bad = int(np.nonzero(~(np.isfinite(x).all(1) & np.isfinite(v).all(1)))[0][0]) + 1
                raise FloatingPointError(f"particle {bad} has a non-finite position or velocity at DEM step {lmp.timestep}")
        with prof.phase("write"):
            ex.write_state(step, sorted_ids, x, v, time=lmp.timestep * dt)

    ids = lmp.ids()
    if ids.size != n0 or ids.min() != 1 or ids.max() != n0 or np.unique(ids).size != n0:
        return fail(EXIT_INVARIANT, f"particle ids must be 1..{n0} (the deck's data file numbers them so)")
    local_rows = np.arange(n0, dtype=np.intp)
    sorted_ids = np.arange(1, n0 + 1)
    try:
        state(args.first_exchange)
    except FloatingPointError as exc:
        return fail(EXIT_INVARIANT, str(exc))
    every = args.thermo_every or k
    ck = args.checkpoint_every
    for n in range(args.first_exchange + 1, args.exchanges + 1):
        path = ex.to_dem(n)
        with prof.phase("wait"):
            outcome = ex.wait(path, args.timeout, lambda: pid_alive(args.coupler_pid) and not ex.stop_file.exists())
        if ex.stop_file.exists() and not path.exists():
            lmp.set_logging(True)
            lmp.command(f'print "sandstorm coupled worker: stop requested after fluid step {n - 1}"')
            lmp.close()
            return 0
        if outcome != "ready":
            reason = "the coupler process is gone" if outcome == "dead" else f"no forces within {args.timeout:g} s"
            return fail(EXIT_PEER_GONE, f"{reason} (waiting for {path.name})")
        with prof.phase("read"):
            force = ex.read_forces(n, n0)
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


if __name__ == "__main__":
    sys.exit(main())
