"""Strong scaling of a coupled run over MPI ranks: wall time per fluid step and its parts.

    sandstorm bench scaling [--scene S] [--steps N] [--dem-ranks 1,2] [--gas-ranks 1,2] [--out FILE.json]
    python -m orchestrator.bench.scaling --seed-size --steps 200

For every combination of P DEM ranks and M gas ranks it runs the same coupled scene for N
fluid steps (start-up excluded) in one invocation, reads the three processes' step profiles
(docs/coupling-speed.md) and prints, in ms per fluid step: the wall time of the loop; the
DEM (LIGGGHTS' own steps, rank 0), the particle side (void fraction, drag, census on rank 0),
the gas (sandFoam's solve), the exchange (record writes and reads of all three processes) and
the coupler's own work; then the ratio of each wall time to the first row's. The cost model
of docs/scaling.md is checked against these parts.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from ..run.coupled import run_coupled
from ..runtime.exchange.timings import read_timings
from ..scene import Scene, load_scene
from .scenes import seed_sized

PARTS = {
    "dem": (("liggghts", "solve"),),
    "particle_side": (("liggghts", "particle_side"), ("liggghts", "drag"), ("liggghts", "set_force")),
    "gas": (("sandFoam", "solve"), ("sandFoam", "set_fields")),
    "exchange": (("coupler", "gas_write"), ("coupler", "gas_read"), ("coupler", "dem_write"), ("coupler", "dem_read"),
                 ("liggghts", "write"), ("liggghts", "read"), ("sandFoam", "read"), ("sandFoam", "write")),
    "coupler": (("coupler", "feed_and_drag"), ("coupler", "bookkeeping")),
}
"""Each part of a fluid step and the profile phases (process, phase) it sums."""


def parse_counts(text: str) -> list[int]:
    try:
        counts = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        counts = []
    if not counts or min(counts) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: give rank counts as positive integers, e.g. 1,2")
    return counts


def measure(scene: Scene, work: Path, steps: int, dem_ranks: int, gas_ranks: int) -> dict:
    """One coupled run of ``steps`` fluid steps on the given ranks: wall per step and its parts."""
    run = work / f"p{dem_ranks}-m{gas_ranks}"
    run.mkdir(parents=True)
    kwargs = {"gas_ranks": gas_ranks} if gas_ranks > 1 else {}
    r = run_coupled(scene, run, "liggghts", max_fluid_steps=steps, dem_ranks=dem_ranks, **kwargs)
    t = r.timing
    n = max(t.fluid_steps, 1)
    profiles = {"coupler": read_timings(run, "coupler"), "liggghts": read_timings(run, "liggghts"),
                "sandFoam": read_timings(run / "gas", "sandFoam")}
    parts = {}
    for part, phases in PARTS.items():
        parts[part] = 1e3 * sum(((profiles.get(p) or {}).get("phases", {}).get(ph, {}).get("wall_s", 0.0))
                                for p, ph in phases) / n
    loop = t.prepare_s + t.gas_s + t.dem_s + t.bookkeeping_s
    return {"scene": scene.name, "particles": scene.particles.count, "dem_ranks": dem_ranks, "gas_ranks": gas_ranks,
            "fluid_steps": n, "wall_ms": 1e3 * loop / n, "parts_ms": parts, "profiles": profiles}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="cases/quickstart")
    ap.add_argument("--seed-size", action="store_true", help="the seed-sized bed (11,000 grains) made from --scene")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--dem-ranks", type=parse_counts, default=[1, 2])
    ap.add_argument("--gas-ranks", type=parse_counts, default=[1])
    ap.add_argument("--out", type=Path, help="also write the rows as JSON")
    args = ap.parse_args(argv)
    scene = load_scene(args.scene)
    if args.seed_size:
        scene = seed_sized(scene)
    rows = []
    with tempfile.TemporaryDirectory(prefix="sandstorm-scaling-") as tmp:
        for m in args.gas_ranks:
            for p in args.dem_ranks:
                t0 = time.perf_counter()
                rows.append(measure(scene, Path(tmp), args.steps, p, m))
                print(f"[bench] {scene.name} on {p} DEM + {m} gas ranks: measured in"
                      f" {time.perf_counter() - t0:.0f} s", flush=True)
    first = rows[0]["wall_ms"]
    print(f"\n{scene.name}: {scene.particles.count} grains, {args.steps} fluid steps; ms per fluid step")
    print(f"{'P':>3s} {'M':>3s} {'wall':>8s} {'DEM':>8s} {'particles':>10s} {'gas':>8s} {'exchange':>9s}"
          f" {'coupler':>8s} {'wall / first':>13s}")
    for r in rows:
        q = r["parts_ms"]
        print(f"{r['dem_ranks']:3d} {r['gas_ranks']:3d} {r['wall_ms']:8.2f} {q['dem']:8.2f} {q['particle_side']:10.2f}"
              f" {q['gas']:8.2f} {q['exchange']:9.2f} {q['coupler']:8.2f} {r['wall_ms'] / first:13.2f}")
    print("DEM and particles: rank 0's share; gas: sandFoam's solve; exchange: record writes and reads of the"
          " three processes; the rest of the wall time is waiting")
    if args.out is not None:
        args.out.write_text(json.dumps({"steps": args.steps, "rows": rows}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
