"""Synthetic run directories for the statistics tests: known answers, no solver."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from orchestrator.output.contacts import ContactFrame, write_contacts
from orchestrator.output.particles import ParticleFrame, write_particles
from orchestrator.run.inputs import run_record
from orchestrator.scene import scene_from_dict

D = 3.3e-4
RHO_P = 2650.0
MASS = RHO_P * np.pi * D**3 / 6


def scene_dict(length=0.02, height=0.05, count=100, duration=1.0, interval=0.01, gas=None):
    d = {
        "name": "synthetic",
        "domain": {"dimension": "2d", "length_x_m": length, "height_y_m": height},
        "particles": {"count": count, "diameter_m": D, "density_kg_m3": RHO_P},
        "contact": {"law": "hooke/stiffness", "kn_n_m": 1500.0, "kt_n_m": 1500.0,
                    "gamman_kg_s": 0.002, "gammat_kg_s": 0.002, "friction": 0.4},
        "time": {"dem_dt_s": 1e-5, "duration_s": duration},
        "output": {"particles_interval_s": interval, "contacts": True},
        "gravity": {"acceleration_m_s2": 9.81},
    }
    if gas is not None:
        d["gas"] = gas
    return d


def frame(step, pos, vel, ids=None) -> ParticleFrame:
    pos = np.asarray(pos, dtype=float)
    n = pos.shape[0]
    return ParticleFrame(
        step=step,
        id=np.arange(1, n + 1) if ids is None else np.asarray(ids),
        position_m=pos,
        velocity_m_s=np.asarray(vel, dtype=float),
        force_n=np.zeros((n, 3)),
        angular_velocity_rad_s=np.zeros((n, 3)),
        radius_m=np.full(n, D / 2),
        mass_kg=np.full(n, MASS),
    )


def contacts(step, p1, p2, f1) -> ContactFrame:
    p1 = np.atleast_2d(np.asarray(p1, dtype=float))
    n = p1.shape[0]
    return ContactFrame(step, p1, np.atleast_2d(np.asarray(p2, dtype=float)), np.arange(n) + 1,
                        np.arange(n) + 1001, np.zeros(n, dtype=bool), np.atleast_2d(np.asarray(f1, dtype=float)))


def lattice_bed(length, top, spacing=D):
    """Particles at rest on a square lattice from y = D/2 to ``top`` (a bed with a sharp surface)."""
    xs = np.arange(spacing / 2, length, spacing)
    ys = np.arange(D / 2, top, spacing)
    X, Y = np.meshgrid(xs, ys)
    return np.column_stack([X.ravel(), Y.ravel(), np.zeros(X.size)])


def write_run(run_dir: Path, scene_d: dict, frames, contact_frames=(), dt=None) -> Path:
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    scene = scene_from_dict(scene_d)
    (run_dir / "run.json").write_text(json.dumps(run_record(scene, None, "liggghts")))
    box = ((0.0, scene.domain.length_x_m), (0.0, scene.domain.height_y_m), (-D, D))
    for f in frames:
        write_particles(run_dir / "post" / f"particles_{f.step}.vtp", f)
    for c in contact_frames:
        write_contacts(run_dir / "post" / f"contacts_{c.step}.txt", c, box)
    return run_dir


def write_saltation_run(run_dir: Path, seed: int, length=0.02, height=0.1, bed_top=0.002, decay_m=0.008,
                        speed_m_s=3.0, grains=2500, snapshots=30) -> float:
    """A resting lattice bed under an exponential saltation layer of ``grains`` moving at
    ``speed_m_s``, one snapshot per 0.01 s. Returns the height where the layer starts."""
    rng = np.random.default_rng(seed)
    bed = lattice_bed(length, bed_top)
    y_b = bed[:, 1].max() + D / 2
    frames = []
    for s in range(snapshots):
        y = y_b + rng.exponential(decay_m, grains)
        y = y[y < height]
        salt = np.column_stack([rng.uniform(0, length, y.size), y, np.zeros(y.size)])
        vel = np.column_stack([np.full(y.size, speed_m_s), rng.normal(0, 0.2, y.size), np.zeros(y.size)])
        frames.append(frame(1000 * s, np.vstack([bed, salt]), np.vstack([np.zeros_like(bed), vel])))
    write_run(run_dir, scene_dict(length, height, duration=snapshots * 0.01), frames)
    return y_b
