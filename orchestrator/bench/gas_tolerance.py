"""What the gas's pressure tolerance costs and changes in a coupled run.

    python -m orchestrator.bench.gas_tolerance [--scene cases/quickstart] [--spin-up-s 0.2]
        [--from RUN_DIR] [--continue-s 0.01] [--tolerances 1e-8 1e-9 1e-7 1e-6 1e-5]

Runs the scene once to ``--spin-up-s`` (its checkpoint there; the quickstart saltates by then),
or takes the last checkpoint of an earlier run (``--from``, e.g. the seed case's), then
continues it ``--continue-s`` from that checkpoint at each pressure tolerance
(``gas.solver.pressure_tolerance``; the first is the reference), with sandFoam logging every
step. For each tolerance it prints the GAMG iterations of the last pressure corrector, the
continuity error (sandFoam's "sum local"), the ms per step sandFoam spent solving (its profile;
on a loaded machine the iterations are the steadier cost), and against the reference: the
largest change of the gas velocity at the end in any cell and in any row's mean (in units of
u*), and of Q(t) over the continuation (in % of the reference's mean Q).

A granular bed is chaotic: any change, however small, moves the grains apart within a few
hundred fluid steps, and with them the air in the cells they cross. A tolerance tighter than
the reference (1e-9 by default) shows that floor: a looser tolerance whose changes are no larger
changes nothing but the chaos.
"""

from __future__ import annotations

import argparse
import re
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..rundir import checkpoint
from ..run.coupled import run_coupled
from ..runtime.exchange.timings import read_timings
from ..gas.case import case_options
from ..gas.foamio import read_internal_field, time_dirs
from ..gas.solver import GasSolver
from ..scene import Scene, load_scene
from .scenes import with_sections

P_LINE = re.compile(r"Solving for p, Initial residual = \S+, Final residual = \S+, No Iterations (\d+)")
CONTINUITY = re.compile(r"continuity error: sum local = (\S+)")


def with_changes(scene: Scene, duration_s: float, pressure_tolerance: float | None = None) -> Scene:
    """The scene ending (and checkpointing) at ``duration_s``, at ``pressure_tolerance`` when given."""
    gas = {}
    if pressure_tolerance is not None:  # the scene's other solver settings kept
        kept = scene.gas.solver.model_dump(mode="json") if scene.gas.solver is not None else {}
        gas["solver"] = {**kept, "pressure_tolerance": pressure_tolerance}
    return with_sections(scene, time={"duration_s": duration_s}, output={"checkpoint_interval_s": duration_s},
                         gas=gas)


def log_counts(log_text: str) -> tuple[list[int], list[float]]:
    """Iterations of each step's last pressure corrector, and the continuity errors, from a
    sandFoam log written every step."""
    final = []
    for block in log_text.split("\nTime = ")[1:]:
        its = P_LINE.findall(block)
        if its:
            final.append(int(its[-1]))
    return final, [float(x) for x in CONTINUITY.findall(log_text)]


def continue_at(scene: Scene, spun: Path, run: Path, tolerance: float, end_s: float) -> dict:
    """Continue the spun-up run in ``run`` at ``tolerance``; what it cost and where it ended."""
    shutil.copytree(spun, run)
    sc = with_changes(scene, end_s, tolerance)
    _, info = checkpoint.latest(run)
    gas = GasSolver(sc, options=case_options(sc, start_time=info.gas_time, log_interval=1))
    result = run_coupled(sc, run, "liggghts", restart=True, gas=gas)
    steps = result.fluid_steps - info.step
    iterations, continuity = log_counts(gas.log_file.read_text())
    last = time_dirs(GasSolver.case_dir(run))[-1][1]
    profile = read_timings(GasSolver.case_dir(run), "sandFoam") or {"phases": {}}
    solve = profile["phases"].get("solve", {}).get("wall_s", float("nan"))
    q = result.transport[result.transport[:, 0] > info.time_s + 1e-12]
    u = read_internal_field(last / "U", gas.n_cells)
    rows = u[:, 0].reshape(-1, gas.mesh.ny, gas.mesh.nx).mean(axis=(0, 2))  # cells run x, then y, then z
    return {"tolerance": tolerance, "steps": steps, "iterations": iterations, "continuity": continuity,
            "solve_ms": 1e3 * solve / max(steps, 1), "U": u, "U_rows": rows, "Q": q}


def bench(scene: Scene, start: Path, start_s: float, continue_s: float, tolerances: list[float],
          work: Path) -> list[dict]:
    """Continue the checkpoint in ``start`` (at ``start_s``) at each tolerance."""
    rows = [continue_at(scene, start, work / f"tol-{tol:g}", tol, start_s + continue_s) for tol in tolerances]
    ref = rows[0]
    u_star = scene.gas.u_star_m_s
    for r in rows:
        r["dU_u_star"] = float(np.abs(r["U"] - ref["U"]).max() / u_star)
        r["dU_rows_u_star"] = float(np.abs(r["U_rows"] - ref["U_rows"]).max() / u_star)
        n = min(len(r["Q"]), len(ref["Q"]))
        r["dQ_percent"] = float(100 * np.abs(r["Q"][:n, 1] - ref["Q"][:n, 1]).max() / abs(ref["Q"][:n, 1].mean()))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="cases/quickstart")
    ap.add_argument("--spin-up-s", type=float, default=0.2)
    ap.add_argument("--from", dest="start", type=Path, help="continue this run's last checkpoint (no spin-up)")
    ap.add_argument("--continue-s", type=float, default=0.01)
    ap.add_argument("--tolerances", type=float, nargs="+", default=[1e-8, 1e-9, 1e-7, 1e-6, 1e-5])
    args = ap.parse_args(argv)
    scene = load_scene(args.scene)
    with tempfile.TemporaryDirectory(prefix="sandstorm-bench-") as tmp:
        if args.start is None:
            start, start_s = Path(tmp) / "spin-up", args.spin_up_s
            start.mkdir()
            run_coupled(with_changes(scene, start_s), start, "liggghts")
        else:
            found = checkpoint.latest(args.start)
            if found is None:
                raise SystemExit(f"{args.start}: no checkpoint to continue from")
            start, start_s = args.start, found[1].time_s
        rows = bench(scene, start, start_s, args.continue_s, args.tolerances, Path(tmp))
    print(f"{scene.name}: {rows[0]['steps']} fluid steps from t = {start_s:g} s at each pressure tolerance"
          f" (reference {args.tolerances[0]:g})")
    print(f"{'tolerance':>10s} {'GAMG its':>9s} {'continuity':>11s} {'solve ms':>9s} {'dU cell':>9s}"
          f" {'dU row':>9s} {'dQ %':>8s}")
    for r in rows:
        its = np.mean(r["iterations"]) if r["iterations"] else float("nan")
        cont = np.mean(r["continuity"]) if r["continuity"] else float("nan")
        print(f"{r['tolerance']:10.0e} {its:9.1f} {cont:11.2e} {r['solve_ms']:9.2f} {r['dU_u_star']:9.2e}"
              f" {r['dU_rows_u_star']:9.2e} {r['dQ_percent']:8.4f}")
    print("GAMG its: mean iterations of the last pressure corrector per step; continuity: mean 'sum local';"
          " dU cell / row: largest change of the gas velocity in a cell / of a row's mean Ux at the end, in u*;"
          " dQ: largest change of Q(t), % of the mean Q")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
