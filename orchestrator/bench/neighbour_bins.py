"""What the neighbour-bin size costs LIGGGHTS on a saltating bed as tall as the seed's.

    python -m orchestrator.bench.neighbour_bins [--steps 2000] [--flying 1500] [--speed 26.5]

The seed case's box is 0.35 m tall, and its fastest grains move at about 26 m/s, so that the
neighbour lists are rebuilt every few DEM steps (docs/coupling-speed.md). This bench builds a
state like it: the seed's box (0.15 m x 0.35 m, 2D, its linear contacts and time step), a settled
hexagonal bed 20 rows deep, and ``--flying`` grains spread evenly in height up to 0.3 m, moving
downwind at up to ``--speed`` m/s. It runs raw LIGGGHTS ``--steps`` steps on it twice, with the
deck as sandstorm writes it (``neigh_modify binsize`` = the cutoff) and with the bin size left to
LIGGGHTS (half the cutoff), and prints LIGGGHTS' own loop time, neighbour-list builds and the
share of the neighbour work, and the ratio of the loop times.
"""

from __future__ import annotations

import argparse
import math
import re
import tempfile
from pathlib import Path

import numpy as np

from ..dem.liggghts.deck import DATA_FILE, DECK_FILE, render_data_file, render_deck
from ..dem.liggghts.runner import LiggghtsSolver
from ..initial.placement import InitialState
from ..rundir.layout import RunDir
from ..scene.model import Scene
from .dem import D, seed_grains_scene

LENGTH_M, HEIGHT_M, ROWS = 0.15, 0.35, 20
BINSIZE = re.compile(r"^(neigh_modify\s+delay 0) binsize \S+$", re.M)
LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps")
BUILDS = re.compile(r"Neighbor list builds = (\d+)")
NEIGH = re.compile(r"^Neigh\s+(?:time \(%\) = \S+ \(|\|\s*\S+\s*\|\s*\S+\s*\|\s*\S+\s*\|\s*\S+\s*\|\s*)([0-9.]+)", re.M)


def scene_and_state(steps: int, flying: int, speed_m_s: float, seed: int = 2010) -> tuple[Scene, InitialState]:
    spacing = (1.0 - 1e-6) * D
    cols = int(LENGTH_M / spacing)
    width = cols * spacing
    r, c = np.meshgrid(np.arange(ROWS), np.arange(cols), indexing="ij")
    bed = np.zeros((ROWS * cols, 3))
    bed[:, 0] = np.mod((c + 0.5 * (r % 2)).ravel() * spacing + 0.25 * spacing, width)
    bed[:, 1] = 0.5 * spacing + r.ravel() * spacing * math.sqrt(3.0) / 2.0
    rng = np.random.default_rng(seed)
    top = bed[:, 1].max() + 2 * D
    air = np.zeros((flying, 3))
    air[:, 0] = rng.uniform(0.0, width, flying)
    air[:, 1] = np.linspace(top, 0.3, flying)
    vel = np.zeros((len(bed) + flying, 3))
    vel[len(bed):, 0] = speed_m_s * rng.uniform(0.0, 1.0, flying)
    vel[len(bed):, 1] = rng.normal(0.0, 0.5, flying)
    n = len(bed) + flying
    scene = seed_grains_scene("bench-neighbour-bins", "a saltating bed in the seed's box, for the neighbour-bin"
                              " benchmark", width, HEIGHT_M, n, steps, {"bottom": True, "top": True})
    return scene, InitialState(np.vstack([bed, air]), vel, np.zeros((n, 3)))


def run_deck(scene: Scene, state: InitialState, deck: str, where: Path) -> dict:
    RunDir(where).post.mkdir(parents=True)
    (where / DECK_FILE).write_text(deck)
    (where / DATA_FILE).write_text(render_data_file(scene, state))
    LiggghtsSolver(scene).execute(where)
    log = RunDir(where).log("liggghts").read_text()
    loop, builds, neigh = LOOP.findall(log)[-1], BUILDS.findall(log), NEIGH.findall(log)
    return {"loop_s": float(loop[0]), "steps": int(loop[1]), "builds": int(builds[-1]) if builds else -1,
            "neigh_percent": float(neigh[-1]) if neigh else float("nan")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--flying", type=int, default=1500, help="grains in the air")
    ap.add_argument("--speed", type=float, default=26.5, help="the fastest grain's speed, m/s")
    args = ap.parse_args(argv)
    scene, state = scene_and_state(args.steps, args.flying, args.speed)
    ours = render_deck(scene)
    if not BINSIZE.search(ours):
        raise SystemExit("the rendered deck has no 'neigh_modify delay 0 binsize' line to compare against")
    default = BINSIZE.sub(r"\1", ours)
    rows = {}
    with tempfile.TemporaryDirectory(prefix="sandstorm-bench-") as tmp:
        for name, deck in (("bins one cutoff wide (sandstorm)", ours), ("LIGGGHTS' default bins", default)):
            rows[name] = run_deck(scene, state, deck, Path(tmp) / str(len(rows)))
    print(f"{scene.particles.count} grains ({args.flying} in the air, up to {args.speed:g} m/s),"
          f" {args.steps} DEM steps in a {LENGTH_M:g} m x {HEIGHT_M:g} m box")
    print(f"{'':34s} {'loop s':>8s} {'builds':>7s} {'neigh %':>8s}")
    for name, r in rows.items():
        print(f"{name:34s} {r['loop_s']:8.2f} {r['builds']:7d} {r['neigh_percent']:8.1f}")
    a, b = (r["loop_s"] for r in rows.values())
    print(f"default / sandstorm loop time: {b / a:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
