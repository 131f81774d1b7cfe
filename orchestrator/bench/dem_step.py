"""Why LIGGGHTS' step costs more coupled than alone: the coupled worker's step taken apart.

    python -m orchestrator.bench.dem_step [--scene cases/quickstart] [--seed-size] [--steps 300] [--rounds 3]

``bench.coupling`` finds LIGGGHTS' ``solve`` phase in a coupled run 1.4-1.5 times its time
alone (docs/coupling-speed.md). This bench runs, without any exchange, the same N fluid steps
of K DEM steps on the coupled deck through LIGGGHTS' library, adding one ingredient of the
coupled worker's step at a time:

1. ``one run``: the deck without its drag fixes, one ``run N*K`` (LIGGGHTS alone);
2. ``chunks``: the same, ``run K pre no post no`` N times (the worker's way of stepping);
3. ``drag fix``: with ``fix couple/cfd/force``, its array set every fluid step (to zero);
4. ``particle side``: also the worker's per-particle work between the runs (positions and
   velocities, the census, the void fraction and the drag against a still gas, the per-cell
   sums), as ``orchestrator.coupling.particle_side`` does it;
5. ``wind``: the same against the wind the coupled run starts from (the gas's log-law start,
   held fixed): the grains the wind moves collide and rebuild their neighbour lists more often
   than a bed at rest, work that is the coupled physics, not the exchange.

Each variant runs in a process of its own (one LIGGGHTS instance per process, as in the
worker) on the same initial state; the variants run in turn, ``--rounds`` times, so that a
change of the machine's load shows as a spread rather than a bias. It prints the wall and CPU milliseconds of LIGGGHTS' steps per fluid step (median and range
over the rounds) and each variant's ratio to ``one run``; what the coupled run's ``solve`` adds
beyond variant 4 is the price of the exchange itself (the other processes, the waits).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..coupling.particle_side import ParticleSide
from ..dem.liggghts.deck import DECK_FILE
from ..dem.liggghts.library import LiggghtsLibrary
from ..dem.liggghts.runner import LiggghtsSolver
from ..errors import SolverFailed
from ..gas.initial import scene_start
from ..inputs.mesh import block_mesh
from ..scene import Scene, load_scene, scene_from_dict
from .scenes import seed_sized

VARIANTS = ("one run", "chunks", "drag fix", "particle side", "wind")
SCENE_FILE = "bench-scene.json"
SPEED_BOUND_M_S = 1e3
"""the census's speed bound: any value, it only counts grains above it"""


@dataclass(frozen=True)
class Timing:
    """LIGGGHTS' steps and the worker's own work of one variant, in seconds for all N fluid steps."""

    solve_wall_s: float
    solve_cpu_s: float
    side_wall_s: float
    mean_position_m: tuple[float, float, float]
    """the grains' mean position at the end: variants 1-3 must step the same grains the same way"""


def measure(scene: Scene, run_dir: Path, variant: str, steps: int) -> Timing:
    """One variant on a fresh LIGGGHTS instance in ``run_dir`` (holding the coupled deck)."""
    k = scene.coupling.dem_steps_per_fluid_step
    here = Path.cwd()
    os.chdir(run_dir)
    lmp = LiggghtsLibrary(log_file=None)
    try:
        lmp.file(Path(DECK_FILE))
        if variant in ("one run", "chunks"):
            lmp.command("unfix drag")
            lmp.command("unfix drag_coupling")
        lmp.command("run 0 post no")
        lmp.set_logging(False)
        if variant == "one run":
            w0, c0 = time.perf_counter(), time.process_time()
            lmp.command(f"run {steps * k} pre no post no")
            return Timing(time.perf_counter() - w0, time.process_time() - c0, 0.0, _mean_position(lmp))
        mesh = block_mesh(scene)
        side = ParticleSide(scene, mesh, SPEED_BOUND_M_S) if variant in ("particle side", "wind") else None
        gas_u = np.zeros((mesh.n_cells, 3))
        if variant == "wind":
            start = scene_start(scene)
            gas_u = start.fields["U"] if start is not None else gas_u
        zero = np.zeros((lmp.nlocal, 3))
        solve_w = solve_c = side_w = 0.0
        if side is not None:
            side.prepare(lmp.per_atom("x").copy(), lmp.per_atom("v").copy(), gas_u)
        for n in range(1, steps + 1):
            t0 = time.perf_counter()
            if side is not None:
                force = side.force(n, gas_u)
                lmp.external_force()[:, :] = force
            elif variant == "drag fix":
                lmp.external_force()[:, :] = zero
            t1, c1 = time.perf_counter(), time.process_time()
            lmp.command(f"run {k} pre no post no")
            t2, c2 = time.perf_counter(), time.process_time()
            solve_w += t2 - t1
            solve_c += c2 - c1
            if side is not None:
                ids, x, v = lmp.ids(), lmp.per_atom("x").copy(), lmp.per_atom("v").copy()
                side.census(ids, x, v)
                side.force_cells()
                side.prepare(x, v, gas_u)
            side_w += (t1 - t0) + (time.perf_counter() - t2)
        return Timing(solve_w, solve_c, side_w, _mean_position(lmp))
    finally:
        lmp.close()
        os.chdir(here)


def _mean_position(lmp: LiggghtsLibrary) -> tuple[float, float, float]:
    return tuple(float(c) for c in lmp.per_atom("x").mean(axis=0))


def measure_apart(run_dir: Path, variant: str, steps: int) -> Timing:
    """``measure`` in a process of its own (``--variant``): LIGGGHTS' style tables are global,
    a second instance in one process is not the worker's situation."""
    argv = [sys.executable, "-m", "orchestrator.bench.dem_step", "--variant", variant, "--run-dir", str(run_dir),
            "--steps", str(steps)]
    done = subprocess.run(argv, capture_output=True, text=True)
    if done.returncode != 0:
        tail = "\n".join((done.stdout + done.stderr).splitlines()[-10:])
        raise SolverFailed("LIGGGHTS (dem_step bench)", f"exited with {done.returncode}:\n{tail}",
                           command=argv, run_dir=run_dir)
    t = json.loads(done.stdout.splitlines()[-1])
    return Timing(**{**t, "mean_position_m": tuple(t["mean_position_m"])})


def prepare(scene: Scene, run: Path) -> None:
    """The coupled deck and the scene in ``run``, for ``measure_apart``."""
    LiggghtsSolver(scene).write_input(run)
    (run / SCENE_FILE).write_text(json.dumps(scene.model_dump(mode="json")))


def under_wind_s(scene: Scene, work: Path, steps: int) -> float:
    """Wall seconds of LIGGGHTS' own steps over ``steps`` fluid steps of the ``wind`` variant: the
    DEM alone doing the work the coupled run's grains make it do, without any exchange."""
    run = work / "dem-under-wind"
    prepare(scene, run)
    return measure_apart(run, "wind", steps).solve_wall_s


def bench(scene: Scene, steps: int, rounds: int) -> dict[str, list[Timing]]:
    """Every variant, ``rounds`` times in turn, on the scene's initial state."""
    out: dict[str, list[Timing]] = {v: [] for v in VARIANTS}
    with tempfile.TemporaryDirectory(prefix="sandstorm-bench-dem-step-") as tmp:
        run = Path(tmp)
        prepare(scene, run)
        for _ in range(rounds):
            for v in VARIANTS:
                out[v].append(measure_apart(run, v, steps))
    return out


def table(name: str, steps: int, timings: dict[str, list[Timing]]) -> list[str]:
    """The variants' ms per fluid step: LIGGGHTS' steps (wall, CPU) and the worker's own work."""
    def ms(xs):
        return [1e3 * x / steps for x in xs]

    base = statistics.median(ms(t.solve_wall_s for t in timings["one run"]))
    lines = [f"{name}: LIGGGHTS' steps per fluid step, ms (median of {len(timings['one run'])} rounds, range)",
             f"  {'variant':14s} {'wall':>8s} {'range':>15s} {'cpu':>8s} {'x one run':>10s} {'worker own':>11s}"]
    for v, ts in timings.items():
        wall, cpu, side = ms(t.solve_wall_s for t in ts), ms(t.solve_cpu_s for t in ts), ms(t.side_wall_s for t in ts)
        med = statistics.median(wall)
        lines.append(f"  {v:14s} {med:8.2f} {min(wall):7.2f}-{max(wall):7.2f} {statistics.median(cpu):8.2f}"
                     f" {med / base:10.2f} {statistics.median(side):11.2f}")
    ref = timings["one run"][0].mean_position_m
    same = [f"{v} {'yes' if all(t.mean_position_m == ref for t in timings[v]) else 'NO'}" for v in VARIANTS[1:3]]
    lines.append("  the same grains' end state as one run (mean position to the bit): " + ", ".join(same)
                 + "; particle side: the drag of a still gas slows the grains; wind: the start's wind moves them")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="cases/quickstart")
    ap.add_argument("--seed-size", action="store_true", help="the seed-sized bed of bench.coupling (11,000 grains)")
    ap.add_argument("--steps", type=int, default=300, help="fluid steps per variant")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, help="also write the timings as JSON")
    ap.add_argument("--variant", choices=VARIANTS, help=argparse.SUPPRESS)
    ap.add_argument("--run-dir", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.variant is not None:  # one measurement, in this process: bench() runs each so
        scene = scene_from_dict(json.loads((args.run_dir / SCENE_FILE).read_text()))
        print(json.dumps(measure(scene, args.run_dir, args.variant, args.steps).__dict__))
        return 0
    if args.steps < 1 or args.rounds < 1:
        ap.error(f"--steps and --rounds must be >= 1 (got {args.steps}, {args.rounds})")
    scene = load_scene(args.scene)
    if scene.coupling is None or scene.gas is None:
        ap.error(f"--scene {args.scene}: a coupled scene is needed (it has no [coupling] or no [gas])")
    if args.seed_size:
        scene = seed_sized(scene)
    timings = bench(scene, args.steps, args.rounds)
    print("\n".join(table(f"{scene.name} ({scene.particles.count} grains, {args.steps} fluid steps of"
                          f" {scene.coupling.dem_steps_per_fluid_step} DEM steps)", args.steps, timings)))
    if args.out is not None:
        args.out.write_text(json.dumps({"scene": scene.name, "steps": args.steps,
                                        "timings": {v: [t.__dict__ for t in ts] for v, ts in timings.items()}},
                                       indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
