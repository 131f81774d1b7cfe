"""Q(t) of the lowered-wind runs (docs/validation/wind-tunnel.md, section 9): the figure and its CSV.

    .venv/bin/python cases/wind-tunnel/lowered/plot.py OUT_DIR RUN_DIR [RUN_DIR ...]

Each RUN_DIR is a lowered-<u*> run (restarted from the 2D sweep's u* = 0.5 m/s point at 6 s).
Writes OUT_DIR/lowered.png (Q averaged over 0.1 s against time, with the Bagnold / Duran-Kok
band of each u*) and OUT_DIR/lowered.csv (per run: u*, when the bed came to rest and how long
transport lasted after the lowering, the mean Q and the grains in flight until then).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.output.particles import particle_files, read_particles  # noqa: E402
from orchestrator.placement import FROZEN_TYPE  # noqa: E402
from orchestrator.scene import scene_from_dict  # noqa: E402
from orchestrator.study.metrics import read_transport  # noqa: E402
from orchestrator.validation.laws import Sand, band  # noqa: E402

LOWERED_AT_S = 6.0
BIN_S = 0.1


def in_flight(run_dir: Path, scene, t0: float, t1: float) -> float:
    """Mean number of grains faster than sqrt(g d) and more than 2 d above the resting grains' top,
    over the snapshots from t0 to t1."""
    d, dt = scene.particles.diameter_m, scene.time.dem_dt_s
    counts = []
    for step, path in particle_files(run_dir):
        if not t0 - 1e-9 <= step * dt <= t1 + 1e-9:
            continue
        f = read_particles(path, step)
        mobile = f.types != FROZEN_TYPE
        y, speed = f.position_m[mobile, 1], np.linalg.norm(f.velocity_m_s[mobile], axis=1)
        top = np.percentile(y[speed < 0.01], 99) if np.any(speed < 0.01) else 0.0
        counts.append(int(np.sum((speed > np.sqrt(9.81 * d)) & (y > top + 2 * d))))
    return float(np.mean(counts)) if counts else float("nan")


def main(out_dir: Path, runs: list[Path]) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    rows = []
    shown_before = False
    for run in sorted(runs, key=lambda r: -json.loads((r / "run.json").read_text())["scene"]["gas"]["friction_velocity_m_s"]):
        scene = scene_from_dict(json.loads((run / "run.json").read_text())["scene"])
        u = scene.gas.u_star_m_s
        t, q = read_transport(run)
        edges = np.arange(5.0, t.max() + BIN_S, BIN_S)
        idx = np.digitize(t, edges)
        centres = np.array([0.5 * (edges[i - 1] + edges[i]) for i in range(1, len(edges)) if np.any(idx == i)])
        means = np.array([q[idx == i].mean() for i in range(1, len(edges)) if np.any(idx == i)])
        before = centres < LOWERED_AT_S
        if not shown_before:  # the sweep point's last second, the same in every run
            ax.plot(np.append(centres[before], LOWERED_AT_S), np.append(means[before], means[~before][:1]),
                    color="0.4", label="u* = 0.5 m/s (the sweep point)")
            shown_before = True
        line, = ax.plot(np.insert(centres[~before], 0, LOWERED_AT_S),
                        np.insert(means[~before], 0, means[before][-1] if before.any() else means[0]),
                        label=f"u* = {u:g} m/s")
        lo, hi = band([u], Sand(scene.particles.diameter_m, scene.particles.density_kg_m3, scene.gas.density_kg_m3))
        ax.axhspan(float(lo[0]), float(hi[0]), xmin=0.0, xmax=1.0, color=line.get_color(), alpha=0.12)
        summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
        end = float(t.max())
        rest = summary.get("at_rest_from_s") if summary.get("ended_at_rest_s") is not None else None
        moving_until = float(rest) if rest is not None and rest > LOWERED_AT_S else end
        after = (t >= LOWERED_AT_S) & (t <= moving_until)
        rows.append({
            "u_star_m_s": u, "lowered_at_s": LOWERED_AT_S, "ran_to_s": round(end, 4),
            "at_rest_from_s": "" if rest is None else round(float(rest), 4),
            "lasted_s": round(moving_until - LOWERED_AT_S, 4),
            "Q_while_moving_kg_m_s": float(q[after].mean()),
            "band_lo_kg_m_s": float(lo[0]), "band_hi_kg_m_s": float(hi[0]),
            "grains_in_flight_while_moving": in_flight(run, scene, LOWERED_AT_S, moving_until),
        })
    ax.axvline(LOWERED_AT_S, color="k", ls=":", lw=1)
    ax.text(LOWERED_AT_S + 0.03, ax.get_ylim()[1] * 0.95, "wind lowered from u* = 0.5 m/s", fontsize=8, va="top")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("Q, mean over 0.1 s (kg/m/s)")
    ax.set_title("2D: saltation at u* = 0.5 m/s, then the wind lowered (shaded: Bagnold / Duran-Kok band of each u*)",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "lowered.png", dpi=110)
    with open(out_dir / "lowered.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main(Path(sys.argv[1]), [Path(a) for a in sys.argv[2:]])
