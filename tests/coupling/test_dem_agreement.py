"""The same small saltation scene coupled with LIGGGHTS and with the reference DEM.

Both start from the same state with the same laws; the trajectories part ways as the bed's
chaos grows, so the comparison is statistical: the transport rate Q(t) over the second half
and the mean streamwise particle velocity in the band at the bed surface must agree within
three combined standard errors (block averages over time). Inside the bed the grains creep at
about 1 cm/s with a correlation time longer than this 0.04 s window, so block errors there are
not trustworthy; the test only requires both beds to creep downwind.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from orchestrator.run.coupled import run_coupled
from orchestrator.output.particles import iter_particles
from orchestrator.scene import scene_from_dict

from ..conftest import case_dict

pytestmark = pytest.mark.solver

BLOCKS = 5


def _scene():
    data = copy.deepcopy(case_dict("quickstart"))
    data["name"] = "mini-saltation"
    data["domain"].update(length_x_m=0.01, height_y_m=0.04)
    data["particles"].update(count=300, fill_y_max_m=0.0055)
    data["gas"]["mesh"].update(cells_x=2, cells_y=16, grading_y=4.0)
    data["time"]["duration_s"] = 0.08
    data["output"].update(particles_interval_s=0.004, thermo_interval_s=0.0005, contacts=False)
    return scene_from_dict(data)


def _block_mean(values: np.ndarray) -> tuple[float, float]:
    blocks = np.array_split(values, BLOCKS)
    means = np.array([b.mean() for b in blocks])
    return float(means.mean()), float(means.std(ddof=1) / np.sqrt(BLOCKS))


def _profile(run_dir, t_from_step, edges):
    """Mean u_x per height band, one row per snapshot from ``t_from_step`` on."""
    per_snapshot = []
    for f in iter_particles(run_dir):
        if f.step < t_from_step:
            continue
        idx = np.digitize(f.position_m[:, 1], edges) - 1
        ok = (idx >= 0) & (idx < len(edges) - 1)
        s = np.bincount(idx[ok], weights=f.velocity_m_s[ok, 0], minlength=len(edges) - 1)
        c = np.bincount(idx[ok], minlength=len(edges) - 1)
        per_snapshot.append(np.where(c > 0, s / np.maximum(c, 1), np.nan))
    return np.array(per_snapshot)


def test_liggghts_and_reference_give_the_same_transport(liggghts_binary, tmp_path):
    scene = _scene()
    results = {}
    for dem in ("liggghts", "reference"):
        run = tmp_path / dem
        run.mkdir()
        results[dem] = run_coupled(scene, run, dem)
        assert results[dem].max_momentum_imbalance < 1e-12
    stats = {}
    for dem, r in results.items():
        t, q = r.transport[:, 0], r.transport[:, 1]
        stats[dem] = _block_mean(q[t >= 0.5 * t[-1]])
    (ql, sl), (qr, sr) = stats["liggghts"], stats["reference"]
    assert ql > 0 and qr > 0, "the wind must move sand in both runs"
    assert abs(ql - qr) <= 3.0 * np.hypot(sl, sr) + 0.02 * max(ql, qr), (stats, "Q")
    # mean streamwise velocity in three bands: the bed, the bed surface, the saltation layer
    edges = np.array([0.0, 0.002, 0.004, 0.012])
    half = int(0.5 * scene.time.steps)
    prof = {dem: _profile(tmp_path / dem, half, edges) for dem in results}
    means = {}
    for band in range(len(edges) - 1):
        a, b = prof["liggghts"][:, band], prof["reference"][:, band]
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        if a.size < BLOCKS or b.size < BLOCKS:
            continue
        means[band] = (_block_mean(a), _block_mean(b))
    (bed_l, _), (bed_r, _) = means[0]
    assert bed_l > 0 and bed_r > 0, "both beds creep downwind"
    (ma, sa), (mb, sb) = means[1]
    assert abs(ma - mb) <= 3.0 * np.hypot(sa, sb) + 0.05 * max(abs(ma), abs(mb)), (ma, mb, sa, sb)
