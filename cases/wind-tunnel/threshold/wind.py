"""The air over the bed during a threshold run: row-mean wind at a few heights and the air's shear
stress at the bed surface, at every written gas time (docs/validation/wind-tunnel.md, section 8).

    .venv/bin/python cases/wind-tunnel/threshold/wind.py RUN_DIR [t1 t2 ...]

Prints, per time: U_x (row mean) at 1 d, 3 d and 10 d above the bed surface (the surface of the
nearest particle snapshot), at 30 mm and in the top row, the column's air momentum per unit
area (sum alpha rho U_x dy, kg/m/s) and the air stress rho (nu + nu_t) dU/dy at 2 d above the
surface (Pa; the imposed one is rho u*^2).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from orchestrator.stats.bed import measure_bed
from orchestrator.gas.foamio import read_internal_field, time_dirs
from orchestrator.inputs.mesh import block_mesh
from orchestrator.output.particles import particle_files, read_particles
from orchestrator.scene import scene_from_dict


def main(run_dir: Path, want: list[float]) -> None:
    info = json.loads((run_dir / "run.json").read_text())
    scene = scene_from_dict(info["scene"])
    mesh = block_mesh(scene)
    y = mesh.y_centres
    dy = np.diff(mesh.y_edges)
    rho, mu = scene.gas.density_kg_m3, scene.gas.viscosity_pa_s
    d = scene.particles.diameter_m
    dt = scene.time.dem_dt_s
    snaps = particle_files(run_dir)
    snap_t = np.array([s * dt for s, _ in snaps])
    print(f"# {run_dir}: u* = {scene.gas.friction_velocity_m_s} m/s, imposed stress {rho * scene.gas.u_star_m_s**2:.3f} Pa")
    print("t_s surface_mm U_1d U_3d U_10d U_30mm U_top M_air_kg_m_s tau_2d_Pa")
    for t, tdir in time_dirs(run_dir / "gas"):
        if want and not any(abs(t - w) < 1e-6 for w in want):
            continue
        try:
            U = read_internal_field(tdir / "U", mesh.n_cells)
            a = read_internal_field(tdir / "alpha", mesh.n_cells) if (tdir / "alpha").exists() else np.ones(mesh.n_cells)
            nut = read_internal_field(tdir / "nut", mesh.n_cells) if (tdir / "nut").exists() else np.zeros(mesh.n_cells)
        except Exception as e:
            print(f'# {t}: {e}')
            continue
        ux = mesh.by_rows(np.broadcast_to(U, (mesh.n_cells, 3))[:, 0])
        al = mesh.by_rows(np.broadcast_to(a, (mesh.n_cells,)))
        nt = mesh.by_rows(np.broadcast_to(nut, (mesh.n_cells,)))
        i = int(np.argmin(abs(snap_t - t)))
        step, path = snaps[i]
        s = measure_bed(scene, read_particles(path, step)).surface_height_m
        at = lambda h: float(np.interp(h, y, ux))
        h2 = s + 2 * d
        j = int(np.searchsorted(y, h2))
        grad = (ux[j] - ux[j - 1]) / (y[j] - y[j - 1])
        nu_t = 0.5 * (nt[j] + nt[j - 1])
        tau = rho * (mu / rho + nu_t) * grad
        m_air = float(np.sum(al * rho * ux * dy))
        print(f"{t:.2f} {s * 1e3:.2f} {at(s + d):.3f} {at(s + 3 * d):.3f} {at(s + 10 * d):.3f} {at(0.03):.3f}"
              f" {ux[-1]:.3f} {m_air:.4f} {tau:.3f}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), [float(x) for x in sys.argv[2:]])
