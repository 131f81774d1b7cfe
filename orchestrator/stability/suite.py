"""Run the hard cases and print one verdict line per case with its key metrics.

    python -m orchestrator.stability [--dem liggghts|reference] [--case NAME ...] [--out DIR]

(the lead wires ``sandstorm stability`` to :func:`main`). For every case:

1. the pre-flight check (``orchestrator.checks.preflight`` plus the watchdog's initial-overlap
   check); a case that must be refused passes when it is refused with its code, and a
   stable case that is refused fails;
2. the run: dry cases through the DEM solver (``DemSolver.execute``), coupled cases through
   ``run_coupled`` with the watchdog on every exchange;
3. the metrics, from every particle snapshot (and, for coupled runs, every exchange):
   max speed, energy ratio, particles lost, max overlap / d, momentum imbalance, wall time.

Energy ratio: E = translational + rotational kinetic + potential (m g y) + elastic energy of
the overlaps; E_rest = N m g d/2 (every grain at rest on the floor; 0 without gravity).
The ratio is max over snapshots of (E - E_rest) / (E0 - E_rest + E_wind), where E_wind = 0
for dry runs and, for coupled runs, 1/2 N m (U_gas,max + sqrt(2 g H))^2, the most the gas
can give the grains. A stable run keeps it at most 1 + ENERGY_TOLERANCE.
Momentum imbalance: for coupled runs the worst per-step |sum F_p + gas gain| / sum |F_p|;
for dry runs, where walls and gravity exchange momentum, it is not defined (shown as "-").
"""

from __future__ import annotations

import argparse
import fnmatch
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from ..errors import RunDirBusy, SandstormError
from ..checks.preflight import preflight
from ..rundir.lock import RunLock
from ..scene import Scene, scene_from_dict
from ..runtime.watchdog import Watchdog
from ..checks.bounds import elastic_energy_j, max_overlap_fraction
from .cases import CASES, Case, case_by_name
from ..scene.tomlfile import to_toml

ENERGY_TOLERANCE = 0.01
"""Allowed excess of the energy ratio over 1 (integration error of a resolved contact)."""


@dataclass
class CaseResult:
    case: str
    expect: str
    verdict: str  # "stable", "refused", "FAILED"
    ok: bool
    reason: str = ""
    metrics: dict = field(default_factory=dict)
    wall_s: float = 0.0

    def row(self) -> list[str]:
        m = self.metrics

        def f(key, fmt):
            v = m.get(key)
            if v is None or (isinstance(v, float) and not math.isfinite(v)):
                return "-"
            return format(v, fmt)

        return [self.case, ("ok " if self.ok else "BAD ") + self.verdict, f("max_speed_m_s", ".3g"),
                f("energy_ratio", ".4f"), f("particles_lost", "d"), f("max_overlap_d", ".4f"),
                f("momentum_imbalance", ".1e"), f("bounded_cells_max", "d"), f("max_gas_speed_m_s", ".3g"),
                f"{self.wall_s:.1f}"]


HEADER = ["case", "verdict", "max |v| m/s", "E ratio", "lost", "max ovl/d", "mom imb", "bnd cells", "gas |U| m/s",
          "wall s"]


def refusal(scene: Scene) -> list:
    """Error findings that refuse a scene: the pre-flight (which includes the initial-overlap check)."""
    return [f for f in preflight(scene) if f.level == "error"]


def run_case(case: Case, out_dir: Path, dem: str = "liggghts") -> CaseResult:
    t0 = time.perf_counter()
    data = case.build()
    scene = scene_from_dict(data, source=case.name)
    errors = refusal(scene)
    if errors:
        codes = [f.code for f in errors]
        reason = "; ".join(f.line() for f in errors)
        ok = case.expect == "refused" and case.refused_code in codes
        if case.expect == "refused" and not ok:
            reason = f"refused, but not with [{case.refused_code}]: {reason}"
        return CaseResult(case.name, case.expect, "refused", ok, reason, wall_s=time.perf_counter() - t0)
    if case.expect == "refused":
        return CaseResult(case.name, case.expect, "FAILED", False,
                          f"the pre-flight accepted it; expected a refusal [{case.refused_code}]",
                          wall_s=time.perf_counter() - t0)
    run_dir = Path(out_dir) / case.name
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "scene.toml").write_text(to_toml(data))
    try:
        metrics = _run(scene, run_dir, dem)
    except SandstormError as exc:
        return CaseResult(case.name, case.expect, "FAILED", False, str(exc).splitlines()[0],
                          wall_s=time.perf_counter() - t0)
    problems = _judge(scene, metrics)
    if case.check is not None:
        extra = case.check(metrics)
        if extra:
            problems.append(extra)
    metrics.pop("vx_history", None)
    wall = time.perf_counter() - t0
    if problems:
        return CaseResult(case.name, case.expect, "FAILED", False, "; ".join(problems), metrics, wall)
    return CaseResult(case.name, case.expect, "stable", True, "", metrics, wall)


def _judge(scene: Scene, m: dict) -> list[str]:
    out = []
    if m["particles_lost"]:
        out.append(f"{m['particles_lost']} particles lost")
    if not math.isfinite(m["energy_ratio"]) or m["energy_ratio"] > 1.0 + ENERGY_TOLERANCE:
        out.append(f"energy ratio {m['energy_ratio']:.4g} above 1 + {ENERGY_TOLERANCE}")
    if not m.get("finite", True):
        out.append("non-finite values in the output")
    return out


# ------------------------------------------------------------------ running
def _run(scene: Scene, run_dir: Path, dem: str) -> dict:
    from ..dem.registry import make_solver
    from ..run.inputs import render_run_files
    from ..rundir.layout import RunDir

    watch = Watchdog(scene, run_dir)
    rd = RunDir(run_dir)
    rd.write(render_run_files(scene, str(run_dir / "scene.toml"), dem))
    rd.post.mkdir(exist_ok=True)
    solver = make_solver(dem, scene)
    extra: dict = {}
    if scene.coupling is not None:
        from ..run.coupled import run_coupled

        result = run_coupled(scene, run_dir, dem)
        rep = result.watchdog
        extra.update(momentum_imbalance=result.max_momentum_imbalance if scene.coupling.two_way else None,
                     bounded_cells_max=result.bounded_cells_max, max_gas_speed_m_s=rep.max_gas_speed_m_s,
                     exchange_max_speed_m_s=rep.max_speed_m_s, fluid_steps=result.fluid_steps,
                     gas_bounding_lines=rep.gas_bounding_lines)
    else:
        solver.execute(run_dir)
    solver.read_results(run_dir)  # checks the snapshots, writes particles.pvd
    extra.update(_snapshot_metrics(scene, run_dir, watch, extra.get("max_gas_speed_m_s")))
    if "exchange_max_speed_m_s" in extra:
        extra["max_speed_m_s"] = max(extra["max_speed_m_s"], extra.pop("exchange_max_speed_m_s"))
    return extra


def _snapshot_metrics(scene: Scene, run_dir: Path, watch: Watchdog, gas_speed: Optional[float]) -> dict:
    """Energy, overlaps, speeds and counts over every snapshot; the watchdog checks each one."""
    from ..output.particles import iter_particles
    from ..initial.placement import particle_total

    p = scene.particles
    m = p.mass_kg
    inertia = p.inertia_kg_m2
    g = scene.gravity.acceleration_m_s2 if scene.gravity is not None else 0.0
    n0 = particle_total(scene)  # with any generated frozen layer
    e_rest = n0 * m * g * p.radius_m if (g and scene.walls.bottom) else 0.0
    energies, vmax, ovl, counts, vx = [], 0.0, 0.0, [], []
    last_ovl = float("nan")
    finite = True
    dt = scene.time.dem_dt_s
    for frame in iter_particles(run_dir):
        x, v, w = frame.position_m, frame.velocity_m_s, frame.angular_velocity_rad_s
        counts.append(frame.count)
        if not (np.isfinite(x).all() and np.isfinite(v).all() and np.isfinite(w).all()):
            finite = False
            continue
        watch.check_particles(frame.step, frame.step * dt, frame.id, x, v, solver="DEM output")
        ke = 0.5 * m * float(np.sum(v * v)) + 0.5 * inertia * float(np.sum(w * w))
        pe = m * g * float(np.sum(x[:, 1]))
        energies.append(ke + pe + elastic_energy_j(scene, x))
        vmax = max(vmax, float(np.sqrt((v * v).sum(axis=1)).max()))
        last_ovl = max_overlap_fraction(scene, x)
        ovl = max(ovl, last_ovl)
        vx.append(v[:, 0].copy())
    e = np.array(energies)
    e_wind = 0.0
    if gas_speed is not None:
        fall = math.sqrt(2.0 * g * scene.domain.height_y_m)
        e_wind = 0.5 * p.count * m * (gas_speed + fall) ** 2  # frozen grains take up none
    denom = e[0] - e_rest + e_wind if e.size else float("nan")
    ratio = float(np.max(e - e_rest) / denom) if e.size and denom > 0 else (0.0 if e.size else float("nan"))
    return {
        "max_speed_m_s": vmax,
        "speed_bound_m_s": watch.speed_bound,
        "energy_ratio": ratio,
        "energy_start_j": float(e[0]) if e.size else float("nan"),
        "energy_end_j": float(e[-1]) if e.size else float("nan"),
        "particles_lost": int(n0 - min(counts)) if counts else n0,
        "max_overlap_d": ovl,
        "final_overlap_d": last_ovl,
        "snapshots": len(counts),
        "finite": finite,
        "vx_history": np.array(vx) if vx else None,
    }


# ------------------------------------------------------------------ table and CLI
def format_table(results: Sequence[CaseResult]) -> str:
    rows = [HEADER] + [r.row() for r in results]
    widths = [max(len(r[i]) for r in rows) for i in range(len(HEADER))]
    lines = []
    for k, r in enumerate(rows):
        lines.append("  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def select(patterns: Sequence[str]) -> list[Case]:
    if not patterns:
        return list(CASES)
    out = []
    for pat in patterns:
        hits = [c for c in CASES if fnmatch.fnmatch(c.name, pat) or pat in c.tags]
        if not hits:
            case_by_name(pat)  # raises KeyError listing the known names
        out += [c for c in hits if c not in out]
    return out


def run_suite(cases: Sequence[Case], out_dir: Path, dem: str = "liggghts", echo=print) -> list[CaseResult]:
    results = []
    for case in cases:
        r = run_case(case, out_dir, dem)
        results.append(r)
        line = f"{r.case}: {'ok' if r.ok else 'BAD'} {r.verdict} ({r.wall_s:.1f} s)"
        if r.reason:
            line += f": {r.reason}"
        echo(line)
    return results


class OneLineParser(argparse.ArgumentParser):
    """An option mistake as one line, like every other sandstorm error (argparse prints usage too)."""

    def error(self, message: str):
        self.exit(2, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


def faults_main(args: argparse.Namespace, argv: list[str]) -> int:
    """``--faults``: the campaign; 0 when every trial passed every check."""
    from .faults import run_campaign

    if args.n < 1:
        print(f"error: sandstorm stability: --n must be at least 1 (given: {args.n})", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / "faults"
    try:
        outcomes = run_campaign(args.n, args.seed, out, args.scene, args.report or out,
                                ["sandstorm", "stability", *argv])
    except (SandstormError, PermissionError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return getattr(exc, "exit_code", 2)
    bad = [o for o in outcomes if not o.ok()]
    print(f"{len(outcomes) - len(bad)} of {len(outcomes)} trials passed every check; {args.report or out}/faults.md")
    return 1 if bad else 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = OneLineParser(prog="sandstorm stability", description="hard cases that must stay stable or be refused")
    ap.add_argument("--dem", default="liggghts", choices=("liggghts", "reference"))
    ap.add_argument("--case", action="append", default=[],
                    help="case name, glob or tag (dry, coupled, refused); repeatable; default all")
    ap.add_argument("--out", type=Path, default=None, help="directory for the case runs (default runs/stability;"
                    " with --faults runs/faults)")
    ap.add_argument("--list", action="store_true", help="list the cases and exit")
    faults = ap.add_argument_group("the fault campaign (orchestrator.stability.faults)")
    faults.add_argument("--faults", action="store_true", help="run the fault campaign instead of the hard cases")
    faults.add_argument("--n", type=int, default=20, help="number of trials (default 20)")
    faults.add_argument("--seed", type=int, default=17, help="seed of the trials' faults and times")
    faults.add_argument("--scene", type=Path, default=Path("cases") / "faults", help="the scene of every trial")
    faults.add_argument("--report", type=Path, default=None,
                        help="where faults.md, .csv and .png go (default: the --out directory)")
    args = ap.parse_args(list(argv) if argv is not None else None)
    if args.faults:
        return faults_main(args, list(argv) if argv is not None else sys.argv[1:])
    args.out = args.out or Path("runs") / "stability"
    if args.list:
        for c in CASES:
            want = f"refused [{c.refused_code}]" if c.expect == "refused" else "stable"
            print(f"{c.name:22s} {want:28s} {c.description}")
        return 0
    try:
        cases = select(args.case)
    except KeyError as exc:
        print(f"error: {exc.args[0]}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        with RunLock(args.out, "sandstorm stability"):
            results = run_suite(cases, args.out, args.dem)
    except RunDirBusy as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print()
    print(format_table(results))
    bad = [r for r in results if not r.ok]
    print(f"\n{len(results) - len(bad)} of {len(results)} cases as expected ({args.dem}, "
          f"{time.perf_counter() - t0:.0f} s); runs in {args.out}")
    return 1 if bad else 0
