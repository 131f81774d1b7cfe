"""Reading a finished DEM run directory, the same for every solver."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ResultReadError
from ..output.contacts import contact_files
from ..output.particles import particle_files, read_particles
from ..output.pvd import write_pvd
from ..rundir.layout import RunDir
from ..scene import Scene
from .base import DemResult


def collect_results(scene: Scene, run_dir: Path, solver: str, extra: dict | None = None) -> DemResult:
    """Check the snapshots, write the ParaView time series and count the particles."""
    snaps = particle_files(run_dir)
    if not snaps:
        raise ResultReadError(f"{run_dir}: the {solver} run wrote no particle snapshots in post/")
    dt = scene.time.dem_dt_s
    rd = RunDir(run_dir)
    write_pvd(rd.particles_pvd, [(step * dt, path.relative_to(rd.path).as_posix()) for step, path in snaps])
    first = read_particles(snaps[0][1], snaps[0][0])
    last = read_particles(snaps[-1][1], snaps[-1][0])
    for frame in (first, last):
        if not (np.all(np.isfinite(frame.position_m)) and np.all(np.isfinite(frame.velocity_m_s))):
            raise ResultReadError(f"{run_dir}: snapshot at step {frame.step} holds NaN or Inf")
    return DemResult(
        run_dir=run_dir,
        solver=solver,
        steps=snaps[-1][0],
        particle_count_start=first.count,
        particle_count_end=last.count,
        wall_time_s=float("nan"),
        snapshots=tuple(snaps),
        contact_snapshots=tuple(contact_files(run_dir)),
        extra=dict(extra or {}),
    )
