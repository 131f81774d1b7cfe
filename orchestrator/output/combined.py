"""The one ParaView file of a coupled run, ``particles-and-gas.pvd``: grains and air at the same times.

Each particle snapshot is block ``particles`` (its ``post/particles_<step>.vtp``) and, when
foamToVTK wrote the gas at that time, block ``gas`` (its ``gas/VTK/gas_<index>.vtm``: the
cells and the patches). The gas is written every particle interval, so every time has both;
a time the gas lacks keeps its particles alone, and gas times without a snapshot are left out.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

from ..errors import ResultReadError
from ..rundir.layout import RunDir
from .pvd import write_collection

PARTICLES, GAS = "particles", "gas"


def gas_series(path: Path) -> list[tuple[float, str]]:
    """(time in s, file name) of foamToVTK's ``gas.vtm.series``, by time."""
    try:
        files = json.loads(Path(path).read_text())["files"]
        rows = [(float(f["time"]), str(f["name"])) for f in files]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ResultReadError(f"{path}: cannot read foamToVTK's time series: {exc!r}") from None
    bad = [t for t, _ in rows if not math.isfinite(t)]
    if bad:
        raise ResultReadError(f"{path}: time {bad[0]} is not a number")
    return sorted(rows)


def pair_times(particles: Sequence[tuple[float, str]], gas: Sequence[tuple[float, str]],
               tolerance_s: float) -> list[tuple[float, str, str | None]]:
    """Each (time, particle file) with the gas file whose time is within ``tolerance_s``, or None."""
    out = []
    for t, p_file in particles:
        near = min(gas, key=lambda g: abs(g[0] - t), default=None)
        out.append((t, p_file, near[1] if near is not None and abs(near[0] - t) <= tolerance_s else None))
    return out


def write_particles_and_gas(run_dir: Path, particles: Sequence[tuple[float, Path]], tolerance_s: float) -> Path:
    """Write ``particles-and-gas.pvd`` from the snapshots (time, file) and the gas's VTK series;
    returns its path. ``tolerance_s`` is how far apart a gas time and a snapshot time may be."""
    rd = RunDir(run_dir)
    vtk = rd.gas_vtk
    gas = [(t, (vtk / name).relative_to(rd.path).as_posix()) for t, name in gas_series(vtk / RunDir.GAS_SERIES)]
    snaps = [(t, Path(p).relative_to(rd.path).as_posix()) for t, p in particles]
    rows = []
    for t, p_file, g_file in pair_times(snaps, gas, tolerance_s):
        rows.append((t, 0, PARTICLES, p_file))
        if g_file is not None:
            rows.append((t, 1, GAS, g_file))
    write_collection(rd.particles_and_gas_pvd, rows)
    return rd.particles_and_gas_pvd
