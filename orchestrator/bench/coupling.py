"""Coupling overhead: a coupled run against the DEM alone and the gas alone on the same steps.

    sandstorm bench coupling [--seed-size]
    python -m orchestrator.bench.coupling [--steps N] [--seed-size | --seed-size-only]
        [--schedule sequential|concurrent] [--out FILE.json]

For a scene and N fluid steps it measures, in one process:

- coupled: the coupler loop of ``run_coupled`` (start-up excluded: both codes are up), with
  each schedule;
- DEM alone: LIGGGHTS running the same particles for N x k steps with the dry deck
  (LIGGGHTS' own loop time);
- gas alone: sandFoam standalone for N steps on the same mesh, from two runs of different
  length so that start-up cancels;

then prints the profile of each coupled run (ms per fluid step in the coupler, the LIGGGHTS
worker and sandFoam: docs/coupling-speed.md) and the two ratios of issue-14's targets:
sequential / (DEM + gas) <= 1.10 on every scene and concurrent / max(DEM, gas) <= 1.25 on
the seed-sized bed.
"""

from __future__ import annotations

import argparse
import json
import re
import tempfile
import time
from pathlib import Path

from ..coupling.coupler import run_coupled
from ..dem.liggghts.runner import LiggghtsSolver
from ..exchange.profile import read_profile
from ..scene import Scene, load_scene, scene_from_dict

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on")


def with_sections(scene: Scene, **sections) -> Scene:
    data = scene.model_dump(mode="json")
    for key, value in sections.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = {**(data.get(key) or {}), **value}
    return scene_from_dict(data)


def seed_sized(scene: Scene) -> Scene:
    """The seed's bed: 11,000 particles in 0.15 m x 0.35 m."""
    data = scene.model_dump(mode="json")
    data["name"] = "seed-size-bench"
    data["domain"].update(length_x_m=0.15, height_y_m=0.35)
    data["particles"].update(count=11000, fill_y_max_m=0.012)
    data["gas"]["mesh"].update(cells_x=30, cells_y=70)
    return scene_from_dict(data)


def dem_alone_per_step(scene: Scene, work: Path, steps: int) -> float:
    """Seconds per DEM step of raw LIGGGHTS on the dry deck (LIGGGHTS' own loop time)."""
    dry = with_sections(scene, gas=None, coupling=None, time={"duration_s": steps * scene.time.dem_dt_s},
                output={"particles_interval_s": steps * scene.time.dem_dt_s, "contacts": False})
    run = work / "dem-alone"
    solver = LiggghtsSolver(dry)
    solver.write_input(run)
    solver.execute(run)
    m = LOOP_RE.findall((run / "log.liggghts").read_text())
    return float(m[-1]) / steps


def gas_alone_per_step(scene: Scene, work: Path, steps: int) -> float:
    from ..gas.case import case_options
    from ..gas.solver import GasSolver

    dt = scene.coupling.fluid_dt_s
    walls = {}
    for n in (max(steps // 4, 1), steps + max(steps // 4, 1)):
        opts = case_options(scene, "standalone", delta_t=dt, end_time=n * dt, write_interval=1e9 * dt, log_interval=100)
        g = GasSolver(scene, options=opts)
        g.write_input(work / f"gas-alone-{n}")
        walls[n] = g.run_tool("sandFoam", [])
    (n1, t1), (n2, t2) = sorted(walls.items())
    return (t2 - t1) / (n2 - n1)


def coupled_loop(scene: Scene, work: Path, steps: int, dem: str = "liggghts") -> dict:
    run = work / f"coupled-{dem}"
    run.mkdir(parents=True, exist_ok=True)
    r = run_coupled(scene, run, dem, max_fluid_steps=steps)
    t = r.timing
    profiles = {name: read_profile(where, name) for name, where in
                (("coupler", run), ("liggghts", run), ("sandFoam", run / "gas"))}
    return {"loop_s": t.prepare_s + t.gas_s + t.dem_s + t.bookkeeping_s, "prepare_s": t.prepare_s + t.bookkeeping_s,
            "gas_s": t.gas_s, "dem_s": t.dem_s, "profiles": profiles}


def bench(scene: Scene, steps: int, schedules=("sequential", "concurrent")) -> list[dict]:
    """One row per coupling schedule, against the same DEM-alone and gas-alone times."""
    k = scene.coupling.dem_steps_per_fluid_step
    rows = []
    with tempfile.TemporaryDirectory(prefix="sandstorm-bench-") as tmp:
        work = Path(tmp)
        dem = dem_alone_per_step(scene, work, steps * k) * steps * k
        gas = gas_alone_per_step(scene, work, steps) * steps
        for schedule in schedules:
            sc = with_sections(scene, coupling={"schedule": schedule})
            coupled = coupled_loop(sc, work / schedule, steps)
            rows.append({"scene": scene.name, "schedule": schedule, "particles": scene.particles.count,
                         "fluid_steps": steps, "coupled_s": coupled["loop_s"], "dem_alone_s": dem,
                         "gas_alone_s": gas, "overhead": (coupled["loop_s"] - dem - gas) / (dem + gas),
                         "coupler_own_s": coupled["prepare_s"], "profiles": coupled["profiles"]})
    return rows


SEQUENTIAL_TARGET = 1.10
CONCURRENT_TARGET = 1.25


def ratios(rows: list[dict]) -> list[tuple[str, float, float, bool]]:
    """(what, measured ratio, target, within) of issue-14's targets, from one bench."""
    out = []
    for r in rows:
        if r["schedule"] == "sequential":
            x = r["coupled_s"] / (r["dem_alone_s"] + r["gas_alone_s"])
            out.append((f"{r['scene']}: sequential / (DEM alone + gas alone)", x, SEQUENTIAL_TARGET,
                        x <= SEQUENTIAL_TARGET))
        elif r["particles"] >= 10000:
            x = r["coupled_s"] / max(r["dem_alone_s"], r["gas_alone_s"])
            out.append((f"{r['scene']}: concurrent / max(DEM alone, gas alone)", x, CONCURRENT_TARGET,
                        x <= CONCURRENT_TARGET))
    return out


def profile_lines(row: dict) -> list[str]:
    """The per-process profile of one coupled run, in ms per fluid step."""
    n = max(row["fluid_steps"], 1)
    lines = [f"profile of {row['scene']} ({row['schedule']}), ms per fluid step (CPU ms of the waits):"]
    for process in ("coupler", "liggghts", "sandFoam"):
        prof = row["profiles"].get(process)
        if not prof:
            lines.append(f"  {process:9s} (no profile written)")
            continue
        parts = []
        for name, ph in prof["phases"].items():
            cpu = ph.get("cpu_s")
            extra = f" (cpu {1e3 * cpu / n:.2f})" if name.endswith("wait") and cpu is not None else ""
            parts.append(f"{name} {1e3 * ph['wall_s'] / n:.2f}{extra}")
        lines.append(f"  {process:9s} " + ", ".join(parts))
        wakes = prof.get("wake") or {}
        for side, w in ([("", wakes)] if "wakes" in wakes else wakes.items()):
            if isinstance(w, dict) and w.get("wakes"):
                label = f"{side} " if side else ""
                lines.append(f"  {'':9s} {label}doorbell: {w['wakes']} wake-ups, latency mean"
                             f" {1e6 * w['latency_mean_s']:.0f} us, max {1e6 * w['latency_max_s']:.0f} us")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="cases/quickstart")
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--seed-size", action="store_true", help="also the seed-sized bed (11,000 particles)")
    ap.add_argument("--seed-size-only", action="store_true", help="the seed-sized bed alone")
    ap.add_argument("--schedule", action="append", choices=("sequential", "concurrent"),
                    help="only this coupling schedule (repeatable; default: both)")
    ap.add_argument("--out", type=Path, help="also write the rows, profiles and ratios as JSON")
    args = ap.parse_args(argv)
    base = load_scene(args.scene)
    scenes = [] if args.seed_size_only else [base]
    if args.seed_size or args.seed_size_only:
        scenes.append(seed_sized(base))
    schedules = tuple(args.schedule) if args.schedule else ("sequential", "concurrent")
    rows = []
    for sc in scenes:
        t0 = time.perf_counter()
        rows.extend(bench(sc, args.steps, schedules))
        print(f"[bench] {sc.name}: measured in {time.perf_counter() - t0:.0f} s", flush=True)
    print()
    print(f"{'scene':18s} {'schedule':11s} {'N':>6s} {'steps':>6s} {'coupled s':>10s} {'DEM alone':>10s}"
          f" {'gas alone':>10s} {'overhead':>9s} {'coupler own':>12s}")
    for r in rows:
        print(f"{r['scene']:18s} {r['schedule']:11s} {r['particles']:6d} {r['fluid_steps']:6d} {r['coupled_s']:10.2f}"
              f" {r['dem_alone_s']:10.2f} {r['gas_alone_s']:10.2f} {100 * r['overhead']:8.1f}%"
              f" {r['coupler_own_s']:11.2f}s")
    print("\noverhead = (coupled - DEM alone - gas alone) / (DEM alone + gas alone); target <= 10%")
    print("sequential: gas step, then DEM (exchange balanced every step); concurrent: both at once on two"
          " cores, the DEM one gas step behind (balanced over the run)")
    print()
    for r in rows:
        print("\n".join(profile_lines(r)))
    print("\ntargets:")
    measured = ratios(rows)
    for what, x, target, ok in measured:
        print(f"  {what:62s} {x:6.2f}  target <= {target:.2f}  {'met' if ok else 'NOT met'}")
    if args.out is not None:
        args.out.write_text(json.dumps({"steps": args.steps, "rows": rows,
                                        "ratios": [dict(zip(("what", "ratio", "target", "met"), m)) for m in measured]},
                                       indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
