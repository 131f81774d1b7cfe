"""Each point against the reference: error of every QoI with its combined uncertainty, and the cost.

    error = point - reference,   sigma = sqrt(sigma_ref^2 + sigma_point^2)

(for window_s points both come from the same run, so this sigma over-states the noise of the
difference). Relative errors are divided by |reference|. Speed-up = reference wall / point wall.
A window_s point has no run of its own: its cost is the reference run's scaled to the
simulated time it needs (the window's end), marked as estimated.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from .knobs import closure_of, contact_time_s
from .metrics import QOIS, Estimate, missing
from .plan import Point
from .runner import PointRun

AT_REST = "at rest"
"""The status of a point whose run ended early, its bed at rest (``coupling.stop_at_rest_s``)."""


@dataclass(frozen=True)
class Error:
    value: float
    sigma: float
    rel: float
    rel_sigma: float


@dataclass
class StudyRow:
    point: Point
    status: str
    wall_s: float
    cpu_s: float
    wall_estimated: bool
    qoi: dict[str, Estimate]
    error: dict[str, Error] = field(default_factory=dict)
    speedup: float = math.nan
    note: str = ""


def error_of(point: Estimate, ref: Estimate) -> Error:
    err = point.value - ref.value
    sig = math.sqrt(ref.sigma**2 + point.sigma**2) if math.isfinite(ref.sigma) and math.isfinite(point.sigma) \
        else math.nan
    scale = abs(ref.value)
    if not math.isfinite(err) or scale == 0:
        return Error(err, sig, math.nan, math.nan)
    return Error(err, sig, err / scale, sig / scale)


def build_rows(points: list[Point], runs: dict[str, PointRun], metrics: dict[str, dict[str, Estimate]],
               notes: dict[str, str], rested: frozenset[str] | set[str] = frozenset()) -> list[StudyRow]:
    ref_point = points[0]
    ref_run = runs.get(ref_point.id)
    duration = ref_point.scene.time.duration_s
    rows = []
    for p in points:
        if p.needs_run:
            r = runs.get(p.id)
            status = r.status if r else "not run"
            if r is not None and r.ok and p.id not in metrics:
                status = AT_REST if p.id in rested else "no stats"
            wall, cpu, est = (r.wall_s, r.cpu_s, False) if r else (math.nan, math.nan, False)
        else:
            status = "analysed" if p.id in metrics else "not analysed"
            scale = p.window_s[1] / duration
            wall = ref_run.wall_s * scale if ref_run else math.nan
            cpu = ref_run.cpu_s * scale if ref_run else math.nan
            est = True
        q = metrics.get(p.id) or {k: missing(notes.get(p.id, status)) for k in QOIS}
        rows.append(StudyRow(p, status, wall, cpu, est, q, note=notes.get(p.id, "")))
    ref = rows[0]
    for row in rows:
        row.error = {k: error_of(row.qoi[k], ref.qoi[k]) for k in QOIS}
    ref.error = {k: Error(0.0, 0.0, 0.0, 0.0) if q.ok else error_of(q, q) for k, q in ref.qoi.items()}
    for row in rows:
        row.speedup = ref.wall_s / row.wall_s if row.wall_s and math.isfinite(row.wall_s) else math.nan
    return rows


def describe(point: Point) -> dict[str, object]:
    """The numbers a knob may move, for the table and the CSV."""
    sc = point.scene
    out: dict[str, object] = {
        "dem_dt_s": sc.time.dem_dt_s,
        "dt_over_tc": sc.time.dem_dt_s / contact_time_s(sc),
        "particles": sc.particles.count,
        "length_x_m": sc.domain.length_x_m,
        "dimension": sc.domain.dimension if sc.domain.depth_z_m is None
        else f"3d ({sc.domain.depth_z_m / sc.particles.diameter_m:g} d)",
        "window_s": f"{point.window_s[0]:g}-{point.window_s[1]:g}",
    }
    if sc.coupling is not None:
        out.update(fluid_dt_s=sc.coupling.fluid_dt_s, dem_steps_per_fluid_step=sc.coupling.dem_steps_per_fluid_step,
                   drag_law=sc.coupling.drag_law)
    if sc.gas is not None:
        out["cells"] = f"{sc.gas.mesh.cells_x}x{sc.gas.mesh.cells_y}"
        out["turbulence"] = closure_of(sc)
    return out


def _cell(e: Error) -> str:
    if not math.isfinite(e.rel):
        return "n/a"
    if not math.isfinite(e.rel_sigma):
        return f"{100 * e.rel:+.1f}"
    return f"{100 * e.rel:+.1f}±{100 * e.rel_sigma:.1f}"


SHORT = {"Q_kg_m_s": "Q", "lambda_m": "lambda", "u_near_bed_m_s": "u_bed", "collision_stress_pa": "F_c bed",
         "air_stress_bed_pa": "tau_air bed"}


def table_lines(rows: list[StudyRow]) -> list[str]:
    """The printed table: relative error in % (± combined 1 sigma), wall time and speed-up."""
    wide = max([34] + [len(r.point.label) for r in rows])
    head = f"{'setting':{wide}s} {'status':11s} {'wall s':>8s} {'speed-up':>8s}  " + " ".join(
        f"{SHORT[k] + ' %':>13s}" for k in QOIS)
    lines = [head, "-" * len(head)]
    for r in rows:
        wall = f"{r.wall_s:.1f}" + ("*" if r.wall_estimated else "") if math.isfinite(r.wall_s) else "-"
        sp = f"{r.speedup:.2f}" if math.isfinite(r.speedup) else "-"
        lines.append(f"{r.point.label:{wide}s} {r.status:11s} {wall:>8s} {sp:>8s}  "
                     + " ".join(f"{_cell(r.error[k]):>13s}" for k in QOIS))
    lines.append("error = (setting - reference) / |reference| in %, ± combined one-sigma uncertainty;"
                 " * = estimated from the reference run (no run of its own)")
    ref = rows[0]
    lines.append("reference values:")
    for k, label in QOIS.items():
        e = ref.qoi[k]
        val = f"{e.value:.4g} ± {e.sigma:.2g}" if e.ok else f"n/a ({e.reason})"
        lines.append(f"  {k:22s} {val}   {label}")
    for r in rows:
        if r.status not in ("ok", "reused", "analysed") and r.note:
            lines.append(f"{r.point.label}: {r.note}")
    return lines


NOISE_SIGMAS = 2.0


def within_noise(row: StudyRow) -> bool:
    """Every QoI the reference has is within NOISE_SIGMAS combined sigma of it (and finite)."""
    finite = [k for k in QOIS if math.isfinite(row.error[k].value)]
    if not finite or any(not math.isfinite(row.qoi[k].value) for k in QOIS if k in finite):
        return False
    return all(abs(row.error[k].value) <= NOISE_SIGMAS * row.error[k].sigma for k in finite)


def recommendations(rows: list[StudyRow]) -> list[str]:
    """Per knob: the cheapest setting indistinguishable from the reference on every QoI."""
    ref = rows[0]
    lines = []
    knobs = [k for k in dict.fromkeys(r.point.knob for r in rows) if k is not None]
    for knob in knobs:
        cands = [r for r in rows[1:] if r.point.knob == knob and r.status in ("ok", "reused", "analysed")
                 and math.isfinite(r.wall_s) and within_noise(r)]
        best = min(cands, key=lambda r: r.wall_s, default=None)
        if best is None or best.wall_s >= ref.wall_s:
            lines.append(f"{knob}: keep the reference value (no cheaper setting within {NOISE_SIGMAS:g} sigma"
                         " on every QoI)")
        else:
            lines.append(f"{knob}: {best.point.value} is within {NOISE_SIGMAS:g} sigma of the reference on every"
                         f" QoI at {best.speedup:.2f}x the speed")
    return lines


def write_csv(rows: list[StudyRow], path: Path) -> Path:
    fields = ["setting", "knob", "value", "status", "wall_s", "wall_estimated", "cpu_s", "speedup"]
    desc_keys: list[str] = []
    for r in rows:
        for k in describe(r.point):
            if k not in desc_keys:
                desc_keys.append(k)
    fields += desc_keys
    for k in QOIS:
        fields += [k, f"{k}_sigma", f"{k}_error", f"{k}_error_sigma", f"{k}_rel_error", f"{k}_rel_error_sigma",
                   f"{k}_reason"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            d: dict[str, object] = {"setting": r.point.label, "knob": r.point.knob or "", "value": _str(r.point.value),
                                    "status": r.status, "wall_s": r.wall_s, "wall_estimated": r.wall_estimated,
                                    "cpu_s": r.cpu_s, "speedup": r.speedup, **describe(r.point)}
            for k in QOIS:
                q, e = r.qoi[k], r.error[k]
                d.update({k: q.value, f"{k}_sigma": q.sigma, f"{k}_error": e.value, f"{k}_error_sigma": e.sigma,
                          f"{k}_rel_error": e.rel, f"{k}_rel_error_sigma": e.rel_sigma, f"{k}_reason": q.reason})
            w.writerow(d)
    return path


def _str(v: Optional[object]) -> str:
    return "" if v is None else str(v)
