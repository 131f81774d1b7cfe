"""The points of a finished wind sweep (a ``sandstorm study`` directory whose knob is the forcing),
read into what the comparison with the data needs.

Per point, from ``study.csv`` (the study's QoIs over its statistics window, one-sigma):
Q, the flux decay length lambda (exponential fit of q(h)) and the mean grain velocity within
2 d above the bed; from the point's run directory: whether Q(t) reached a steady state and
from when (:func:`orchestrator.stats.steady.detect_steady` on ``transport.csv``), the fraction
of the mobile grains moving faster than sqrt(g d) over the window (the onset of motion), and
the log-law fit of the wind over the bed with u* fixed to the imposed one (z0 of a bed at rest).
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import ResultReadError
from ..output.particles import particle_files, read_particles
from ..scene.model import FROZEN_TYPE
from ..scene import Scene, load_scene
from ..stats.bedwind import wind_over_bed
from ..stats.steady import detect_steady
from ..study.metrics import read_transport

MOVING_SPEED_SCALE = 1.0
"""A grain moves when its speed exceeds this many sqrt(g d) (0.057 m/s for 0.33 mm)."""
ONSET_MOVING_FRACTION = 0.001
"""Transport has started when more than this fraction of the mobile grains move, on average over
the window: one grain of 600 (a bed at rest measures exactly 0: its fastest grain creeps at 1e-5 m/s)."""
DRIFT_LIMIT = 0.2
"""A flux is steady over its window when the means of the window's two halves differ by less than
this fraction of the window mean (the trend test of stats.steady alone passed a burst that died
out: its correlation time made the trend insignificant)."""
STUDY_CSV = "study.csv"
STUDY_JSON = "study.json"


@dataclass(frozen=True)
class Value:
    value: float
    sigma: float

    @property
    def ok(self) -> bool:
        return math.isfinite(self.value)


@dataclass(frozen=True)
class SweepPoint:
    """One friction velocity of a sweep."""

    setting: str
    u_star_m_s: float
    status: str
    window_s: tuple[float, float]
    flux_kg_m_s: Value
    decay_length_m: Value
    near_bed_speed_m_s: Value
    steady_from_s: float
    """start of the steady state of Q(t) by stats.steady (NaN: still drifting at the end)"""
    flux_halves_kg_m_s: tuple[float, float]
    """mean Q(t) over the first and the second half of the window (transport.csv)"""
    moving_fraction: float
    z0_fixed_u_star_m_s: float
    """roughness length of the wind fit with u* = the imposed one (meaningful over a bed at rest)"""
    wall_s: float
    near_bed_row_d: float
    """height of the gas rows of the bed zone in diameters (NaN without a bed zone)"""

    @property
    def drift(self) -> float:
        """(second half - first half) / mean of the window's Q (NaN without a flux)."""
        a, b = self.flux_halves_kg_m_s
        mean = 0.5 * (a + b)
        return (b - a) / mean if math.isfinite(mean) and mean > 0 else math.nan

    @property
    def steady(self) -> bool:
        return (math.isfinite(self.steady_from_s) and self.steady_from_s <= self.window_s[0]
                and math.isfinite(self.drift) and abs(self.drift) < DRIFT_LIMIT)

    @property
    def moving(self) -> bool:
        return self.moving_fraction > ONSET_MOVING_FRACTION


@dataclass(frozen=True)
class Sweep:
    name: str
    directory: Path
    scene: Scene
    """the sweep's reference scene (the sand, the air, the dimension)"""
    points: tuple[SweepPoint, ...]

    @property
    def dimension(self) -> str:
        return self.scene.domain.dimension

    def usable(self) -> tuple[SweepPoint, ...]:
        return tuple(p for p in self.points if p.flux_kg_m_s.ok)


def _float(row: dict, key: str) -> float:
    try:
        return float(row.get(key, "nan") or "nan")
    except ValueError:
        return math.nan


def _value(row: dict, key: str) -> Value:
    return Value(_float(row, key), _float(row, f"{key}_sigma"))


def read_sweep(directory: Path) -> Sweep:
    """The sweep in a study directory (``study.csv`` and the points' run directories)."""
    directory = Path(directory)
    path = directory / STUDY_CSV
    if not path.is_file():
        raise ResultReadError(f"{directory}: no {STUDY_CSV} (run `sandstorm study` on the sweep first)")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    meta = json.loads((directory / STUDY_JSON).read_text()) if (directory / STUDY_JSON).is_file() else {}
    points = []
    scene = None
    for row in rows:
        pid = "reference" if row["setting"] == "reference" else row["setting"].replace("=", "-")
        pdir = directory / pid
        point_scene = load_scene(pdir / "scene.toml")
        if scene is None:
            scene = point_scene
        window = _window(row, point_scene)
        run_dir = pdir / "run"
        series = read_transport(run_dir) if run_dir.is_dir() else None
        points.append(SweepPoint(
            setting=row["setting"],
            u_star_m_s=float(point_scene.gas.u_star_m_s),
            status=row["status"],
            window_s=window,
            flux_kg_m_s=_value(row, "Q_kg_m_s"),
            decay_length_m=_value(row, "lambda_m"),
            near_bed_speed_m_s=_value(row, "u_near_bed_m_s"),
            steady_from_s=_steady_from(series),
            flux_halves_kg_m_s=_halves(series, window),
            moving_fraction=_moving_fraction(point_scene, run_dir, window[0]),
            z0_fixed_u_star_m_s=_z0(point_scene, run_dir),
            wall_s=_float(row, "wall_s"),
            near_bed_row_d=_row_height_d(point_scene),
        ))
    if scene is None:
        raise ResultReadError(f"{path}: no points")
    points.sort(key=lambda p: p.u_star_m_s)
    return Sweep(meta.get("name", directory.name), directory, scene, tuple(points))


def _row_height_d(scene: Scene) -> float:
    m = scene.gas.mesh
    if m.bed_zone_m is None:
        return math.nan
    return m.bed_zone_m / m.bed_zone_cells / scene.particles.diameter_m


def _window(row: dict, scene: Scene) -> tuple[float, float]:
    text = row.get("window_s", "")
    if "-" in text:
        a, b = text.split("-", 1)
        return float(a), float(b)
    return 0.5 * scene.time.duration_s, scene.time.duration_s


def _steady_from(series: Optional[tuple[np.ndarray, np.ndarray]]) -> float:
    if series is None or series[0].size < 8:
        return math.nan
    st = detect_steady(*series)
    return float(st.time_s) if st.reached else math.nan


def _halves(series: Optional[tuple[np.ndarray, np.ndarray]], window: tuple[float, float]) -> tuple[float, float]:
    if series is None:
        return math.nan, math.nan
    t, q = series
    mid = 0.5 * (window[0] + window[1])
    first = q[(t >= window[0]) & (t < mid)]
    second = q[(t >= mid) & (t <= window[1] + 1e-9)]
    return (float(first.mean()) if first.size else math.nan, float(second.mean()) if second.size else math.nan)


def _moving_fraction(scene: Scene, run_dir: Path, t0_s: float) -> float:
    """Mean over the snapshots from t0_s of the fraction of mobile grains faster than sqrt(g d)."""
    d = scene.particles.diameter_m
    g = scene.gravity.acceleration_m_s2 if scene.gravity is not None else 9.81
    limit = MOVING_SPEED_SCALE * math.sqrt(g * d)
    fractions = []
    for step, path in particle_files(run_dir):
        if step * scene.time.dem_dt_s < t0_s - 1e-9:
            continue
        frame = read_particles(path, step)
        mobile = frame.types != FROZEN_TYPE
        speed = np.linalg.norm(frame.velocity_m_s[mobile], axis=1)
        fractions.append(float(np.mean(speed > limit)) if speed.size else 0.0)
    return float(np.mean(fractions)) if fractions else math.nan


def _z0(scene: Scene, run_dir: Path) -> float:
    if not run_dir.is_dir():
        return math.nan
    try:
        wind = wind_over_bed(scene, run_dir)
    except (OSError, ValueError, ResultReadError):
        return math.nan
    if wind is None or not wind.known.ok:
        return math.nan
    return float(wind.known.z0_m)


def onset_u_star(sweep: Sweep) -> tuple[Optional[float], Optional[float]]:
    """(highest u* at which the bed stayed at rest, lowest u* at which it moved), either None
    when the sweep does not bracket the onset."""
    rest = [p.u_star_m_s for p in sweep.points if math.isfinite(p.moving_fraction) and not p.moving]
    moved = [p.u_star_m_s for p in sweep.points if math.isfinite(p.moving_fraction) and p.moving]
    below = max((u for u in rest if not moved or u < min(moved)), default=None)
    return below, (min(moved) if moved else None)
