"""What a run directory holds for post-processing: scene, snapshots, contacts, gas times.

Snapshot times are step * scene.time.dem_dt_s (the step is in the file name).
The gas case of a coupled run is ``<run_dir>/gas/`` with OpenFOAM time directories.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import ResultReadError
from ..output.contacts import contact_files
from ..output.particles import particle_files
from ..rundir.layout import RunDir
from ..scene import Scene, scene_from_dict
from ..gas.foam_case import FoamCase


@dataclass(frozen=True)
class Snapshot:
    step: int
    time_s: float
    particles: Path
    contacts: Optional[Path]


@dataclass(frozen=True)
class RunData:
    run_dir: Path
    record: dict  # run.json
    scene: Scene
    snapshots: tuple[Snapshot, ...]
    gas_times: tuple[tuple[float, Path], ...]
    gas_reason: str  # why there are no gas fields ("" when there are)

    @property
    def has_gas(self) -> bool:
        return bool(self.gas_times)

    @property
    def has_contacts(self) -> bool:
        return any(s.contacts is not None for s in self.snapshots)

    @property
    def area_m2(self) -> float:
        return self.scene.domain.length_x_m * self.scene.depth_m


def load_run(run_dir: Path) -> RunData:
    run_dir = Path(run_dir)
    rj = RunDir(run_dir).run_json
    try:
        record = json.loads(rj.read_text())
    except (OSError, ValueError) as exc:
        raise ResultReadError(f"{rj}: cannot read the run record: {exc}") from None
    if "scene" not in record:
        raise ResultReadError(f"{rj}: no 'scene' entry")
    scene = scene_from_dict(record["scene"], source=rj)
    dt = scene.time.dem_dt_s
    contacts = dict(contact_files(run_dir))
    snaps = tuple(
        Snapshot(step, step * dt, path, contacts.get(step)) for step, path in particle_files(run_dir)
    )
    if not snaps:
        raise ResultReadError(f"{run_dir}: no particle snapshots post/particles_<step>.vtp")
    gas_times: tuple = ()
    if scene.gas is None:
        reason = "no gas in this run (the scene has no [gas] section: a dry DEM run)"
    else:
        case = RunDir(run_dir).gas
        gas_times = tuple(gas_time_dirs(case))
        reason = "" if gas_times else f"no gas fields: {case} has no time directory with U"
    return RunData(run_dir, record, scene, snaps, gas_times, reason)


def gas_time_dirs(case_dir: Path) -> list[tuple[float, Path]]:
    """(time, directory) of the case's time directories that hold a U field, by time."""
    return FoamCase(Path(case_dir)).times(with_field="U")
