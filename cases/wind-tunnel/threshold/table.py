"""The table of the threshold runs (docs/validation/wind-tunnel.md, section 8; docs/validation/threshold.csv).

    .venv/bin/python cases/wind-tunnel/threshold/table.py RUN_DIR:VARIANT:COMMAND ... > docs/validation/threshold.csv

Each RUN_DIR is a finished `sandstorm run` directory (transport.csv, run.json, post/*.vtp). Per run:
- Q at 0.1, 0.2, 0.3, 0.5, 1.0, 1.5 and 2.0 s: transport.csv averaged over +-0.05 s around the time (clipped to the run);
- Q over 1-2 s: its mean; the Q of the last 0.25 s over that of 1.0-1.25 s (decay);
- the highest grain above the bed surface in the snapshots of 1-2 s (orchestrator.stats.bed's surface), and the
  fastest grain speed at the last snapshot;
- sustained: Q over 1-2 s > 1e-3 kg/m/s and the last 0.25 s above 1e-3 kg/m/s too, and not decaying:
  "no (decaying)" when the last 0.25 s carries less than 0.3 times the Q of 1.0-1.25 s and is still
  falling (below 0.7 times the 0.25 s before it; a run that drained after an overshoot and holds is
  sustained);
- at_rest_from_s: the time after which |Q| stays below 1e-6 kg/m/s to the end of the run (a run at rest
  was stopped early to save time: then the highest grain is over the last 0.3 s, and the 1-2 s columns
  are empty).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

from orchestrator.stats.bed import measure_bed
from orchestrator.coupling.rest import REST_Q_KG_M_S
from orchestrator.output.particles import particle_files, read_particles
from orchestrator.scene import scene_from_dict

TIMES = (0.1, 0.2, 0.3, 0.5, 1.0, 1.5, 2.0)
HALF = 0.05
SUSTAINED = 1e-3
REST = REST_Q_KG_M_S
DECAYING = 0.3
FALLING = 0.7


def q_at(t, q, at):
    sel = (t >= at - HALF) & (t <= at + HALF)
    return float(q[sel].mean()) if sel.any() else float("nan")


def row(run_dir: Path, variant: str, command: str) -> dict:
    info = json.loads((run_dir / "run.json").read_text())
    scene = scene_from_dict(info["scene"])
    data = np.loadtxt(run_dir / "transport.csv", delimiter=",", skiprows=1)
    t, q = data[:, 0], data[:, 1]
    end = float(t[-1])
    win = (t >= 1.0) & (t <= 2.0)
    moving = np.nonzero(np.abs(q) >= REST)[0]
    rest_from = float(t[moving[-1] + 1]) if moving.size and moving[-1] + 1 < t.size else (0.0 if not moving.size else float("nan"))
    h_from = 1.0 if end >= 2.0 - 1e-6 else max(0.0, end - 0.3)
    last = t >= end - 0.25
    before = (t >= end - 0.5) & (t < end - 0.25)
    early = (t >= 1.0) & (t <= 1.25)
    dt = scene.time.dem_dt_s
    highest, fastest_end = 0.0, float("nan")
    files = particle_files(run_dir)
    for step, path in files:
        if step * dt < h_from - 1e-9:
            continue
        frame = read_particles(path, step)
        mobile = frame.types != 2
        h = frame.position_m[mobile, 1] - measure_bed(scene, frame).surface_height_m
        highest = max(highest, float(h.max()))
    if files:
        step, path = files[-1]
        frame = read_particles(path, step)
        fastest_end = float(np.linalg.norm(frame.velocity_m_s, axis=1).max())
    q12 = float(q[win].mean()) if end >= 2.0 - 1e-6 else float("nan")
    q_last = float(q[last].mean())
    summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").exists() else {}
    out = {
        "variant": variant,
        "u_star_m_s": scene.gas.friction_velocity_m_s,
        "youngs_modulus_pa": scene.contact.youngs_modulus_pa,
        "restitution": scene.contact.restitution,
        "mixing_length": scene.gas.mixing_length,
        "length_x_m": scene.domain.length_x_m,
        "fluid_dt_s": scene.coupling.fluid_dt_s,
        "dem_dt_s": scene.time.dem_dt_s,
        "simulated_s": round(end, 4),
    }
    for at in TIMES:
        out[f"q_{at:.1f}s_kg_m_s"] = f"{q_at(t, q, at):.3g}" if at <= end + 1e-6 else ""
    out["q_mean_1_2s_kg_m_s"] = f"{q12:.3g}" if np.isfinite(q12) else ""
    out["q_last_0.25s_kg_m_s"] = f"{q_last:.3g}"
    out["at_rest_from_s"] = f"{rest_from:.2f}" if np.isfinite(rest_from) else ""
    out["highest_grain_mm"] = f"{highest * 1e3:.2f}"
    out["highest_grain_window_s"] = f"{h_from:.2f}-{end:.2f}"
    out["fastest_grain_end_m_s"] = f"{fastest_end:.3g}"
    if end >= 2.0 - 1e-6:
        ratio = q_last / q[early].mean() if q[early].mean() > 0 else 0.0
        if not (q12 > SUSTAINED and q_last > SUSTAINED):
            out["sustained"] = "no"
        elif ratio < DECAYING and q_last < FALLING * q[before].mean():
            out["sustained"] = (f"no (decaying: last 0.25 s {ratio:.2g} x 1.0-1.25 s,"
                                f" {q_last / q[before].mean():.2g} x the 0.25 s before)")
        else:
            out["sustained"] = "yes"
    else:
        running = (run_dir / "run.lock").exists() and not (run_dir / "failure.txt").exists()
        out["sustained"] = "no" if np.isfinite(rest_from) else ("undecided (still running)" if running else "undecided")
    out["stopped_early"] = ("running" if out["sustained"].endswith("running)") else "yes") if end < 2.0 - 1e-6 else "no"
    out["wall_s"] = round(summary["wall_time_s"]) if "wall_time_s" in summary else ""
    out["command"] = command
    return out


def main(args: list[str]) -> None:
    rows = []
    for a in args:
        run_dir, variant, command = a.split(":", 2)
        rows.append(row(Path(run_dir), variant, command))
    w = csv.DictWriter(sys.stdout, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
