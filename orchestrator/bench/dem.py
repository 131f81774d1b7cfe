"""Benchmark: wall time per particle-step of LIGGGHTS and of the reference DEM.

The bed is a 2D hexagonal packing of the seed's grains (d = 0.33 mm, linear contacts,
k = 1500 N/m, dt = 2e-6 s, gravity, bottom wall, periodic x), 20 rows deep, placed
directly with neighbours touching (spacing (1 - 1e-6) d), i.e. already settled: every
particle has up to 6 contacts (a random settled bed has about 4, so this is on the
expensive side). Widths are chosen for about 1k, 5k and 20k particles.

- LIGGGHTS runs as a subprocess on a deck rendered for the same scene and state.
  Start-up (process launch, reading the data file, setup) is removed by running each bed
  twice, with ``WARMUP`` and ``WARMUP + steps`` steps, and dividing the difference of
  LIGGGHTS' own ``Loop time`` lines (setup excluded) by ``steps * N``. The difference of
  the wall times is shown too; it is coarse because the runner polls the process every
  0.25 s.
- The reference runs in this process: ``WARMUP`` untimed steps, then ``steps`` timed.
- Peak memory of the reference: ``tracemalloc`` peak while building the engine and
  running 50 steps (which include neighbour builds), minus what was allocated before
  (the initial state), per particle, in a separate untimed run.

Run as ``python -m orchestrator.bench.dem``; ``--quick`` uses fewer steps.
"""

from __future__ import annotations

import math
import re
import shutil
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from ..dem.liggghts.deck import DATA_FILE, DECK_FILE, render_data_file, render_deck
from ..initial.placement import InitialState
from ..rundir.layout import RunDir
from ..scene.model import Scene

ROWS = 20
SIZES = (1000, 5000, 20000)
WARMUP = 200
PARTICLE_STEPS = 2.0e7
D = 3.3e-4
SPACING = 1.0 - 1e-6

TARGET_RATIO = 5.0
TARGET_SLOPE = 1.15
TARGET_BYTES_PER_PARTICLE = 2048


def seed_grains_scene(name: str, description: str, width_m: float, height_m: float, n: int, steps: int,
                      walls: dict) -> Scene:
    """A dry 2D periodic box of the seed's grains and linear contacts, dt = 2e-6 s, ``steps`` long."""
    dt = 2.0e-6
    return Scene.model_validate({
        "name": name,
        "description": description,
        "domain": {"dimension": "2d", "length_x_m": width_m, "height_y_m": height_m, "periodic_x": True},
        "particles": {"count": n, "diameter_m": D, "density_kg_m3": 2650.0, "placement": "lattice"},
        "contact": {"law": "hooke/stiffness", "kn_n_m": 1500.0, "kt_n_m": 1500.0, "gamman_kg_s": 0.002,
                    "gammat_kg_s": 0.002, "friction": 0.4},
        "gravity": {"acceleration_m_s2": 9.81},
        "walls": walls,
        "time": {"dem_dt_s": dt, "duration_s": steps * dt},
        "output": {"particles_interval_s": steps * dt, "thermo_interval_s": steps * dt},
    })


def bench_scene(n_target: int, steps: int) -> tuple[Scene, InitialState]:
    cols = max(2, int(round(n_target / ROWS)))
    n = cols * ROWS
    s = SPACING * D
    width = cols * s
    height = 60 * D
    scene = seed_grains_scene(f"bench-bed-{n}", "hexagonal 2D bed for the DEM benchmark", width, height, n,
                              steps, {"bottom": True})
    r = np.arange(ROWS)
    c = np.arange(cols)
    cc, rr = np.meshgrid(c, r)
    x = (cc + 0.5 * (rr % 2)) * s
    y = 0.5 * D * SPACING + rr * s * math.sqrt(3.0) / 2.0
    pos = np.zeros((n, 3))
    pos[:, 0] = np.mod(x.ravel() + 0.25 * s, width)
    pos[:, 1] = y.ravel()
    return scene, InitialState(pos, np.zeros((n, 3)), np.zeros((n, 3)))


def _with_steps(scene: Scene, steps: int) -> Scene:
    data = scene.model_dump()
    dt = scene.time.dem_dt_s
    data["time"]["duration_s"] = steps * dt
    data["output"]["particles_interval_s"] = steps * dt
    data["output"]["thermo_interval_s"] = steps * dt
    return Scene.model_validate(data)


def time_liggghts(scene: Scene, state: InitialState, steps: int, work: Path) -> dict:
    from ..dem.liggghts.runner import LiggghtsSolver

    walls, loops = [], []
    for k, nsteps in enumerate((WARMUP, WARMUP + steps)):
        sc = _with_steps(scene, nsteps)
        rd = work / f"liggghts-{scene.particles.count}-{k}"
        if rd.exists():
            shutil.rmtree(rd)
        RunDir(rd).post.mkdir(parents=True)
        (rd / DECK_FILE).write_text(render_deck(sc))
        (rd / DATA_FILE).write_text(render_data_file(sc, state))
        solver = LiggghtsSolver(sc)
        walls.append(solver.execute(rd))
        m = re.search(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps", RunDir(rd).log("liggghts").read_text())
        loops.append(float(m.group(1)) if m else float("nan"))
    n = scene.particles.count
    return {
        "per_particle_step_s": (loops[1] - loops[0]) / (steps * n),
        "wall_per_particle_step_s": (walls[1] - walls[0]) / (steps * n),
        "startup_s": walls[0] - loops[0],
    }


def time_reference(scene: Scene, state: InitialState, steps: int) -> dict:
    from ..dem.reference.engine import ReferenceEngine

    eng = ReferenceEngine(scene, state)
    eng.step(WARMUP)
    t0 = time.perf_counter()
    eng.step(steps)
    wall = time.perf_counter() - t0
    n = scene.particles.count
    return {"per_particle_step_s": wall / (steps * n), "contacts": eng.contact_count, "pairs": eng.pairs.count,
            "builds": eng.rebuilds}


def memory_reference(scene: Scene, state: InitialState) -> float:
    from ..dem.reference.engine import ReferenceEngine

    tracemalloc.start()
    try:
        base, _ = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        eng = ReferenceEngine(scene, state)
        eng.step(50)
        eng._rebuild()  # make sure a neighbour build is inside the window
        eng.step(5)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return (peak - base) / scene.particles.count


def run(quick: bool = False) -> dict:
    budget = PARTICLE_STEPS / (10 if quick else 1)
    rows = []
    work = Path(tempfile.mkdtemp(prefix="sandstorm-bench-"))
    try:
        for n_target in SIZES:
            steps = max(50, int(budget / n_target))
            scene, state = bench_scene(n_target, steps)
            n = scene.particles.count
            lig = time_liggghts(scene, state, steps, work)
            ref = time_reference(scene, state, steps)
            mem = memory_reference(scene, state)
            rows.append({"n": n, "steps": steps, "liggghts": lig, "reference": ref, "bytes_per_particle": mem})
    finally:
        shutil.rmtree(work, ignore_errors=True)
    ns = np.array([r["n"] for r in rows], dtype=float)
    cost_l = np.array([r["liggghts"]["per_particle_step_s"] for r in rows]) * ns
    cost_r = np.array([r["reference"]["per_particle_step_s"] for r in rows]) * ns
    slope_l = float(np.polyfit(np.log(ns), np.log(cost_l), 1)[0])
    slope_r = float(np.polyfit(np.log(ns), np.log(cost_r), 1)[0])
    return {"rows": rows, "slope_liggghts": slope_l, "slope_reference": slope_r}


def print_results(res: dict) -> bool:
    from rich.console import Console
    from rich.table import Table

    console = Console(width=max(Console().width, 140))
    table = Table(title="DEM benchmark: settled 2D hexagonal bed, seed contact parameters, dt = 2e-6 s")
    for col in ("N", "steps", "LIGGGHTS us/(particle step)", "(from wall times)", "reference us/(particle step)",
                "ratio ref/LIGGGHTS", "contacts", "reference peak memory B/particle"):
        table.add_column(col, justify="right")
    for r in res["rows"]:
        lig = r["liggghts"]["per_particle_step_s"] * 1e6
        ref = r["reference"]["per_particle_step_s"] * 1e6
        table.add_row(str(r["n"]), str(r["steps"]), f"{lig:.4f}", f"{r['liggghts']['wall_per_particle_step_s'] * 1e6:.4f}",
                      f"{ref:.4f}", f"{ref / lig:.2f}", str(r["reference"]["contacts"]), f"{r['bytes_per_particle']:.0f}")
    console.print(table)
    last = res["rows"][-1]
    ratio = last["reference"]["per_particle_step_s"] / last["liggghts"]["per_particle_step_s"]
    checks = [
        (f"ratio at N = {last['n']}", ratio, TARGET_RATIO),
        ("log-log slope of cost vs N, LIGGGHTS", res["slope_liggghts"], TARGET_SLOPE),
        ("log-log slope of cost vs N, reference", res["slope_reference"], TARGET_SLOPE),
        ("reference peak memory per particle (largest N) [B]", last["bytes_per_particle"], TARGET_BYTES_PER_PARTICLE),
    ]
    ok = True
    for label, value, target in checks:
        good = value <= target
        ok &= good
        console.print(f"{label}: {value:.3f} (target <= {target:g}) {'[green]met[/green]' if good else '[red]missed[/red]'}")
    console.print("LIGGGHTS: difference of the Loop times of two runs of different length (start-up and setup"
                  " excluded);"
                  f" measured start-up {np.mean([r['liggghts']['startup_s'] for r in res['rows']]):.2f} s per run")
    return ok


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    res = run(quick="--quick" in argv)
    print_results(res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
