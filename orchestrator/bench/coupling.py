"""Coupling overhead: a coupled run against the DEM alone and the gas alone on the same steps.

    sandstorm bench coupling [--seed-size]
    python -m orchestrator.bench.coupling [--steps N] [--seed-size | --seed-size-only]
        [--schedule sequential|concurrent] [--rounds R] [--out FILE.json]

For a scene and N fluid steps it measures, in rounds (``--rounds``, default 3), each round's
references just before its coupled runs:

- coupled: the coupler loop of ``run_coupled`` (start-up excluded: both codes are up), with
  each schedule;
- DEM alone: LIGGGHTS running the same particles for N x k steps with the dry deck
  (LIGGGHTS' own loop time);
- gas alone: sandFoam standalone for N steps on the same mesh, from two runs of different
  length so that start-up cancels;
- side by side: each of the two again while the other runs its own alone-measurement over and
  over on the other core, with no exchange between them: what the two codes cost each other
  when both cores are busy;
- DEM under the wind: LIGGGHTS stepping the same grains against the gas velocity the coupled
  run starts from, in one process with no exchange (``bench.dem_step``'s ``wind`` variant): the
  work the wind's grains make LIGGGHTS do, which the dry bed of "DEM alone" does not;

then prints the profile of each coupled run of the last round (ms per fluid step in the coupler,
the LIGGGHTS worker and sandFoam: docs/coupling-speed.md), the two ratios of the speed targets
(median and range over the rounds): sequential / (DEM + gas) <= 1.10 on every scene and
concurrent / max(DEM, gas) <= 1.25 on the seed-sized bed; and, for information, each coupled run
against the two codes' own solves in it, the floor that no exchange removes.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import tempfile
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

from ..run.coupled import run_coupled
from ..dem.liggghts.runner import LiggghtsSolver
from ..runtime.exchange.timings import read_timings
from ..scene import Scene, load_scene
from .dem_step import under_wind_s
from .scenes import seed_sized, with_sections

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on")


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


@contextmanager
def beside(load: Callable[[int], object]) -> Iterator[None]:
    """Run ``load(i)`` for i = 0, 1, ... in a thread (its solver in its own process) until the
    block ends and the current call returns: the other core kept busy by the other code."""
    stop = threading.Event()
    errors: list[BaseException] = []

    def loop() -> None:
        i = 0
        while not stop.is_set():
            try:
                load(i)
            except BaseException as exc:  # reported after the block: the measurement is void
                errors.append(exc)
                return
            i += 1

    t = threading.Thread(target=loop, name="bench-load", daemon=True)
    t.start()
    try:
        yield
    finally:
        stop.set()
        t.join()
    if errors:
        raise RuntimeError(f"the side-by-side load failed: {errors[0]}") from errors[0]


def side_by_side(scene: Scene, work: Path, steps: int) -> tuple[float, float]:
    """(DEM, gas) seconds for ``steps`` fluid steps, each measured while the other code runs alone
    beside it, repeatedly, on the other core."""
    k = scene.coupling.dem_steps_per_fluid_step

    def load(measure: Callable[[Scene, Path, int], float], n: int, name: str) -> Callable[[int], None]:
        def once(i: int) -> None:
            where = work / f"{name}-{i}"
            try:
                measure(scene, where, n)
            finally:
                shutil.rmtree(where, ignore_errors=True)
        return once

    with beside(load(gas_alone_per_step, steps, "load-gas")):
        dem = dem_alone_per_step(scene, work / "beside-gas", steps * k) * steps * k
    with beside(load(dem_alone_per_step, steps * k, "load-dem")):
        gas = gas_alone_per_step(scene, work / "beside-dem", steps) * steps
    return dem, gas


def coupled_loop(scene: Scene, work: Path, steps: int, dem: str = "liggghts") -> dict:
    run = work / f"coupled-{dem}"
    run.mkdir(parents=True, exist_ok=True)
    r = run_coupled(scene, run, dem, max_fluid_steps=steps)
    t = r.timing
    profiles = {name: read_timings(where, name) for name, where in
                (("coupler", run), ("liggghts", run), ("sandFoam", run / "gas"))}
    return {"loop_s": t.prepare_s + t.gas_s + t.dem_s + t.bookkeeping_s, "prepare_s": t.prepare_s + t.bookkeeping_s,
            "gas_s": t.gas_s, "dem_s": t.dem_s, "profiles": profiles}


def bench(scene: Scene, steps: int, schedules=("sequential", "concurrent"), rounds: int = 1) -> list[dict]:
    """One row per coupling schedule and round; each round measures its own references (DEM alone,
    gas alone, side by side, under the wind) just before its coupled runs, so that a ratio
    compares measurements taken within a minute of each other on this machine, whose speed drifts
    by tens of per cent from minute to minute."""
    k = scene.coupling.dem_steps_per_fluid_step
    rows = []
    with tempfile.TemporaryDirectory(prefix="sandstorm-bench-") as tmp:
        for i in range(rounds):
            work = Path(tmp) / f"round-{i}"
            dem = dem_alone_per_step(scene, work, steps * k) * steps * k
            gas = gas_alone_per_step(scene, work, steps) * steps
            dem_beside, gas_beside = side_by_side(scene, work, steps)
            dem_wind = under_wind_s(scene, work, steps)
            for schedule in schedules:
                sc = with_sections(scene, coupling={"schedule": schedule})
                coupled = coupled_loop(sc, work / schedule, steps)
                rows.append({"scene": scene.name, "schedule": schedule, "round": i,
                             "particles": scene.particles.count, "fluid_steps": steps,
                             "coupled_s": coupled["loop_s"], "dem_alone_s": dem, "gas_alone_s": gas,
                             "dem_beside_s": dem_beside, "gas_beside_s": gas_beside, "dem_under_wind_s": dem_wind,
                             "overhead": (coupled["loop_s"] - dem - gas) / (dem + gas),
                             "coupler_own_s": coupled["prepare_s"], "profiles": coupled["profiles"]})
            shutil.rmtree(work, ignore_errors=True)
    return rows


def over_rounds(values: list[tuple[str, float]]) -> list[tuple[str, float, float, float]]:
    """(what, median, min, max) of each named value over the rounds, in first-seen order."""
    named: dict[str, list[float]] = {}
    for what, x in values:
        named.setdefault(what, []).append(x)
    return [(what, statistics.median(xs), min(xs), max(xs)) for what, xs in named.items()]


SEQUENTIAL_TARGET = 1.10
CONCURRENT_TARGET = 1.25


def solve_s(row: dict, process: str) -> float | None:
    """Wall seconds of a process's ``solve`` phase in the coupled run, if it wrote its profile."""
    prof = row["profiles"].get(process) or {}
    phase = (prof.get("phases") or {}).get("solve")
    return phase["wall_s"] if phase else None


def floors(rows: list[dict]) -> list[tuple[str, float]]:
    """What the reference runs say of each coupled run, (what, ratio) per row, for information: the
    machine (the two codes side by side), the physics (each code's own solve in the coupled run;
    LIGGGHTS under the start's wind with no exchange bounds the grains' share of it) and what the
    exchange costs beyond the two solves."""
    out = []
    for r in rows:
        if "dem_beside_s" not in r:
            continue
        name, dem, gas = f"{r['scene']} ({r['schedule']})", r["dem_alone_s"], r["gas_alone_s"]
        dem_solve, gas_solve = solve_s(r, "liggghts"), solve_s(r, "sandFoam")
        if r["schedule"] == "concurrent":
            side = max(r["dem_beside_s"], r["gas_beside_s"])
            out.append((f"{name}: side by side / max(DEM alone, gas alone) (the machine)", side / max(dem, gas)))
        if dem_solve is not None:
            out.append((f"{name}: LIGGGHTS' coupled solve / DEM alone", dem_solve / dem))
        if r.get("dem_under_wind_s") is not None:
            out.append((f"{name}: DEM under the start's wind, no exchange / DEM alone (the grains' physics)",
                        r["dem_under_wind_s"] / dem))
        if gas_solve is not None:
            out.append((f"{name}: sandFoam's coupled solve / gas alone (the bed's physics)", gas_solve / gas))
        if dem_solve is None or gas_solve is None:
            continue
        if r["schedule"] == "concurrent":
            floor, base, what = max(dem_solve, gas_solve), max(dem, gas), "max(the two solves) / max(alone)"
        else:
            floor, base, what = dem_solve + gas_solve, dem + gas, "(the two solves) / (DEM alone + gas alone)"
        out.append((f"{name}: floor {what}", floor / base))
        out.append((f"{name}: coupled / the two solves (the exchange's own cost)", r["coupled_s"] / floor))
    return out


def ratios(rows: list[dict]) -> list[tuple[str, float, float, bool, float, float]]:
    """(what, median ratio over the rounds, target, median within target, min, max) of the speed
    targets, each round's ratio from that round's own references."""
    values, targets = [], {}
    for r in rows:
        if r["schedule"] == "sequential":
            what, target = f"{r['scene']}: sequential / (DEM alone + gas alone)", SEQUENTIAL_TARGET
            values.append((what, r["coupled_s"] / (r["dem_alone_s"] + r["gas_alone_s"])))
        elif r["particles"] >= 10000:
            what, target = f"{r['scene']}: concurrent / max(DEM alone, gas alone)", CONCURRENT_TARGET
            values.append((what, r["coupled_s"] / max(r["dem_alone_s"], r["gas_alone_s"])))
        else:
            continue
        targets[what] = target
    return [(what, x, targets[what], x <= targets[what], lo, hi) for what, x, lo, hi in over_rounds(values)]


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
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds of references and coupled runs; ratios are medians over them (default 3)")
    ap.add_argument("--out", type=Path, help="also write the rows, profiles and ratios as JSON")
    args = ap.parse_args(argv)
    if args.steps < 1 or args.rounds < 1:
        ap.error(f"--steps and --rounds must be >= 1 (got {args.steps}, {args.rounds})")
    base = load_scene(args.scene)
    scenes = [] if args.seed_size_only else [base]
    if args.seed_size or args.seed_size_only:
        scenes.append(seed_sized(base))
    schedules = tuple(args.schedule) if args.schedule else ("sequential", "concurrent")
    rows = []
    for sc in scenes:
        t0 = time.perf_counter()
        rows.extend(bench(sc, args.steps, schedules, args.rounds))
        print(f"[bench] {sc.name}: measured in {time.perf_counter() - t0:.0f} s", flush=True)
    print()
    print(f"{'scene':18s} {'schedule':11s} {'round':>5s} {'N':>6s} {'steps':>6s} {'coupled s':>10s} {'DEM alone':>10s}"
          f" {'gas alone':>10s} {'DEM beside':>11s} {'gas beside':>11s} {'DEM wind':>9s} {'overhead':>9s}")
    for r in rows:
        print(f"{r['scene']:18s} {r['schedule']:11s} {r['round']:5d} {r['particles']:6d} {r['fluid_steps']:6d}"
              f" {r['coupled_s']:10.2f} {r['dem_alone_s']:10.2f} {r['gas_alone_s']:10.2f} {r['dem_beside_s']:11.2f}"
              f" {r['gas_beside_s']:11.2f} {r['dem_under_wind_s']:9.2f} {100 * r['overhead']:8.1f}%")
    print("\noverhead = (coupled - DEM alone - gas alone) / (DEM alone + gas alone); target <= 10%")
    print("sequential: gas step, then DEM (exchange balanced every step); concurrent: both at once on two"
          " cores, the DEM one gas step behind (balanced over the run)")
    print("beside: each code alone while the other runs alone on the other core; wind: LIGGGHTS under the"
          " coupled start's wind, no exchange")
    print()
    last = max(r["round"] for r in rows)
    for r in rows:
        if r["round"] == last:
            print("\n".join(profile_lines(r)))
    print(f"\ntargets (median over {args.rounds} round(s), min-max):")
    measured = ratios(rows)
    for what, x, target, ok, lo, hi in measured:
        print(f"  {what:62s} {x:6.2f} ({lo:.2f}-{hi:.2f})  target <= {target:.2f}  {'met' if ok else 'NOT met'}")
    print("\nthe coupled runs against what no exchange can remove (ratios, median, min-max):")
    floor = over_rounds(floors(rows))
    for what, x, lo, hi in floor:
        print(f"  {what:92s} {x:6.2f} ({lo:.2f}-{hi:.2f})")
    if args.out is not None:
        args.out.write_text(json.dumps({"steps": args.steps, "rounds": args.rounds, "rows": rows,
                                        "ratios": [dict(zip(("what", "ratio", "target", "met", "min", "max"), m))
                                                   for m in measured],
                                        "floors": [dict(zip(("what", "ratio", "min", "max"), f)) for f in floor]},
                                       indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
