"""The coupled step against LIGGGHTS alone, on the same saltating state.

    python -m orchestrator.bench.saltating RUN_DIR [--steps 200] [--rounds 2]

From the last checkpoint of RUN_DIR (a coupled LIGGGHTS run, in saltation), in copies of it:

- **LIGGGHTS alone**: the checkpoint's restart file read by the scene's deck without the gas (no drag
  fixes, no exchange; gravity, contacts, walls, the frozen bed and the snapshots as in the run), run
  by the ``liggghts`` binary for ``steps`` and for twice as many fluid steps' worth of DEM steps;
  the difference of the two wall times per DEM step is LIGGGHTS' step without its start-up;
- **coupled**: the run continued from the checkpoint for ``steps`` fluid steps, as ``sandstorm run
  --restart`` would (the worker, sandFoam, the exchange, transport.csv, the snapshots); its loop's
  wall time (start-up excluded) per DEM step.

Rounds alternate the two, so that a change of the machine's load shows as a spread. It prints each
round's milliseconds per DEM step, their ratio, and what one simulated second costs either way.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

from ..dem.liggghts.runner import LiggghtsSolver
from ..rundir import checkpoint
from ..rundir.layout import RunDir
from ..run.coupled import run_coupled
from ..scene import Scene, scene_from_dict

COPIED = ("gas", "checkpoint", "run.json", "transport.csv", "in.liggghts", "particles.data")
"""What a continuation needs of the run directory (not its snapshots)."""


def _scene(run_dir: Path) -> Scene:
    return scene_from_dict(json.loads(RunDir(run_dir).run_json.read_text())["scene"])


def _copy(run_dir: Path, dest: Path) -> Path:
    dest.mkdir(parents=True)
    for name in COPIED:
        src = run_dir / name
        if src.is_dir():
            shutil.copytree(src, dest / name)
        elif src.is_file():
            shutil.copy2(src, dest / name)
    (dest / RunDir.POST).mkdir(exist_ok=True)
    return dest


def _with(scene: Scene, **sections) -> Scene:
    data = scene.model_dump(mode="json")
    for key, value in sections.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = {**data[key], **value}
    return scene_from_dict(data)


def alone_ms(run_dir: Path, scratch: Path, dem_steps: int) -> float:
    """LIGGGHTS alone on the checkpoint's state: ms per DEM step, start-up excluded."""
    scene = _scene(run_dir)
    ck, info = checkpoint.latest(run_dir)
    dt = scene.time.dem_dt_s
    walls = []
    for k, n in enumerate((dem_steps, 2 * dem_steps)):
        dry = _with(scene, gas=None, coupling=None, time={"duration_s": (info.dem_step + n) * dt},
                    output={"checkpoint_interval_s": None})
        work = scratch / f"alone-{k}"
        work.mkdir()
        (work / RunDir.POST).mkdir()
        walls.append(LiggghtsSolver(dry).execute(work, restore=ck))
    return 1e3 * (walls[1] - walls[0]) / dem_steps


def coupled_ms(run_dir: Path, scratch: Path, fluid_steps: int) -> float:
    """The coupled run continued from the checkpoint: ms per DEM step of its loop."""
    scene = _scene(run_dir)
    _, info = checkpoint.latest(run_dir)
    work = _copy(run_dir, scratch / "coupled")
    dt_f = scene.coupling.fluid_dt_s
    longer = _with(scene, time={"duration_s": (info.step + fluid_steps + 1) * dt_f})
    r = run_coupled(longer, work, "liggghts", restart=True, max_fluid_steps=info.step + fluid_steps)
    loop_s = r.wall_time_s - r.timing.startup_s
    return 1e3 * loop_s / (fluid_steps * scene.coupling.dem_steps_per_fluid_step)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m orchestrator.bench.saltating", description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--steps", type=int, default=200, help="fluid steps of each measurement")
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args(argv)
    scene = _scene(args.run_dir)
    k = scene.coupling.dem_steps_per_fluid_step
    if checkpoint.latest(args.run_dir) is None:
        print(f"error: {args.run_dir} has no checkpoint to start from", file=sys.stderr)
        return 2
    ratios, alone, coupled = [], [], []
    for r in range(args.rounds):
        with tempfile.TemporaryDirectory(prefix="bench-saltating-") as tmp:
            a = alone_ms(args.run_dir, Path(tmp), args.steps * k)
            c = coupled_ms(args.run_dir, Path(tmp), args.steps)
        alone.append(a)
        coupled.append(c)
        ratios.append(c / a)
        print(f"round {r + 1}: LIGGGHTS alone {a:.3f} ms per DEM step, coupled {c:.3f} ms: ratio {c / a:.2f}", flush=True)
    per_s = 1.0 / scene.time.dem_dt_s
    print(f"{scene.name}: {scene.particles.count} mobile grains, DEM step {scene.time.dem_dt_s:g} s, {k} per fluid step")
    print(f"  coupled / LIGGGHTS alone: {statistics.median(ratios):.2f} (range {min(ratios):.2f}-{max(ratios):.2f})")
    print(f"  one simulated second: coupled {statistics.median(coupled) * per_s / 6e4:.1f} min,"
          f" LIGGGHTS alone {statistics.median(alone) * per_s / 6e4:.1f} min")
    return 0


if __name__ == "__main__":
    sys.exit(main())
