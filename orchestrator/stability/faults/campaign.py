"""The fault campaign: reference runs, then the seeded trials, then the table and the figure."""

from __future__ import annotations

import shlex
import shutil
import time
from pathlib import Path
from typing import Callable, Sequence

from ...rundir.lock import RunLock
from ...scene import load_scene, resolve_scene_path
from . import inject
from .plan import draw
from .report import write_report
from .trial import Outcome, Reference, run_reference, run_trial


def run_campaign(n: int, seed: int, out: Path, scene_path: Path, report_dir: Path, command: Sequence[str],
                 echo: Callable[[str], None] = print) -> list[Outcome]:
    """``n`` trials on ``scene_path`` in ``out``; the table, CSV and figure go to ``report_dir``."""
    scene_file = resolve_scene_path(scene_path)
    scene = load_scene(scene_file)
    trials = draw(n, seed)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    with RunLock(out, "sandstorm stability --faults"):
        if any(t.kind == "disk-full" for t in trials) and not inject.can_mount(out / "mount-probe"):
            raise PermissionError("disk-full faults need a tmpfs mounted on the run directory"
                                  " (mount -t tmpfs): run as root, or in a container that allows it")
        for old in out.glob("trial-*"):
            shutil.rmtree(old)
        refs: dict[str, Reference] = {}
        for dem in sorted({t.dem for t in trials}):
            refs[dem] = run_reference(scene_file, out, dem)
            echo(f"reference run ({dem}): {refs[dem].live_s:.1f} s live, {refs[dem].particles} particles")
        outcomes = []
        for t in trials:
            o = run_trial(t, scene_file, out, refs[t.dem], scene.particles.diameter_m, scene.time.dem_dt_s)
            outcomes.append(o)
            echo(f"trial {t.index:2d} {t.kind:14s} {t.dem:9s} at {o.fault_wall_s:5.2f} s: "
                 f"{'ok' if o.ok() else 'BAD'}" + (f" ({'; '.join(o.problems)})" if o.problems else ""))
    write_report(outcomes, report_dir, " ".join(shlex.quote(c) for c in command), time.monotonic() - t0)
    return outcomes
