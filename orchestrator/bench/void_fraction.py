"""The particle side's costliest call on a saltating bed: each grain's volume shared among cells.

    python -m orchestrator.bench.void_fraction [--flying 1500] [--calls 30]

On the seed case's mesh (``cases/seed-2010``, 30 x 70 cells) and the saltating state of
``orchestrator.bench.neighbour_bins`` (a settled bed 20 rows deep and grains in the air),
times ``volume_shares`` (the smoothed void fraction's sparse matrix, grains x cells), the
smoothed ``void_fraction`` without that matrix (what a run needs unless its drag is shared
among cells) and ``void_fraction`` with the centre rule, best of ``--calls`` calls, and checks
that the shares add up to one per grain.
"""

from __future__ import annotations

import argparse
import math
import time
from functools import partial

import numpy as np

from ..coupling.voidfraction import void_fraction, volume_shares
from ..inputs.mesh import block_mesh
from ..runtime.heap import keep_freed_memory
from ..scene import load_scene
from .neighbour_bins import scene_and_state


def best_of(calls: int, fn, *args) -> float:
    best = math.inf
    for _ in range(calls):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flying", type=int, default=1500, help="grains in the air")
    ap.add_argument("--calls", type=int, default=30)
    args = ap.parse_args(argv)
    keep_freed_memory()  # as the run's processes do
    mesh = block_mesh(load_scene("cases/seed-2010"))
    scene, state = scene_and_state(1, args.flying, 26.5)
    x, r = state.position_m, scene.particles.radius_m
    shares = volume_shares(mesh, x, r)
    worst = float(np.abs(np.asarray(shares.sum(axis=1)).ravel() - 1.0).max())
    print(f"{len(x)} grains on {mesh.n_cells} cells; each grain's shares add up to 1 within {worst:.1e}")
    smoothed = partial(void_fraction, model="smoothed", with_shares=False)
    for name, fn in (("volume_shares", volume_shares), ("void_fraction (smoothed)", smoothed),
                     ("void_fraction (centre)", void_fraction)):
        t = best_of(args.calls, fn, mesh, x, r)
        print(f"  {name:24s} {1e3 * t:7.2f} ms (best of {args.calls})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
