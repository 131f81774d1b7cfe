"""Velocity statistics, Reynolds stress and the VTK round trip on prescribed particle fields."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.output.particles import read_particles
from orchestrator.stats import Options, analyse, load_run, sample_run
from orchestrator.stats.grid import base_grid, equal_binning
from orchestrator.stats.pipeline import grid_for
from orchestrator.stats.sampling import snapshot_sums
from orchestrator.stats.velocity import correlation_coefficient, fluctuation_moments

from .synth import MASS, frame, lattice_bed, scene_dict, write_run

L, H = 0.02, 0.05
BED_TOP = 0.003
NBIN = 10
RHO = np.linspace(-0.8, 0.8, NBIN)  # prescribed correlation per 10-bin
SU, SV = 1.0, 0.5
PER_BIN = 400
SNAPS = 24


def prescribed_frames(seed=1):
    """A resting lattice bed below 3 mm and, in each of the 10 bins above it, correlated Gaussian velocities."""
    rng = np.random.default_rng(seed)
    bed = lattice_bed(L, BED_TOP)
    edges = np.linspace(0, H, NBIN + 1)
    frames = []
    for s in range(SNAPS):
        pos, vel = [bed], [np.zeros_like(bed)]
        for j in range(1, NBIN):  # bin 0 holds the bed
            lo, hi = edges[j], edges[j + 1]
            y = rng.uniform(lo + 1e-6, hi - 1e-6, PER_BIN)
            x = rng.uniform(0, L, PER_BIN)
            cov = [[SU**2, RHO[j] * SU * SV], [RHO[j] * SU * SV, SV**2]]
            uv = rng.multivariate_normal([2.0, 0.1], cov, PER_BIN)
            pos.append(np.column_stack([x, y, np.zeros(PER_BIN)]))
            vel.append(np.column_stack([uv, np.zeros(PER_BIN)]))
        frames.append(frame(1000 * s, np.vstack(pos), np.vstack(vel)))
    return frames


@pytest.fixture(scope="module")
def prescribed_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("prescribed")
    frames = prescribed_frames()
    write_run(d, scene_dict(L, H, interval=0.01, duration=SNAPS * 0.01), frames)
    run = load_run(d)
    opts = Options(bins=100, replicates=300)
    sample_run(run, d / "stats.h5", grid_for(run, opts))
    res = analyse(d / "stats.h5", run, (0.0, 1.0), opts)
    return frames, res


def test_uv_and_C_recover_the_prescribed_correlation(prescribed_run):
    _, res = prescribed_run
    p = res.binnings["bins10"].profiles
    for j in range(1, NBIN):
        true_uv = RHO[j] * SU * SV
        uv = p.uv
        # the 95 % band (widened by 50 % for the 9 x 2 tests at once) holds the prescribed value
        half = 0.75 * (uv.p97_5[j] - uv.p2_5[j])
        assert abs(uv.value[j] - true_uv) < half + 1e-12, (j, uv.value[j], true_uv, half)
        c = p.C
        half_c = 0.75 * (c.p97_5[j] - c.p2_5[j])
        assert abs(c.value[j] - RHO[j]) < half_c, (j, c.value[j], RHO[j])
        assert abs(c.value[j] - RHO[j]) < 0.05
    # the resting bed has no fluctuations: C undefined (NaN), <u'v'> and R_xy zero
    assert np.isnan(p.C.value[0])
    assert p.reynolds_stress.value[0] == 0.0


def test_reynolds_stress_is_minus_bulk_density_times_uv(prescribed_run):
    _, res = prescribed_run
    b = res.binnings["bins10"]
    p = b.profiles
    vol = L * (H / NBIN) * 3.3e-4
    rho_m = PER_BIN * MASS / vol
    np.testing.assert_allclose(p.rho_m.value[1:], rho_m, rtol=1e-9)
    np.testing.assert_allclose(p.reynolds_stress.value[1:], -rho_m * p.uv.value[1:], rtol=1e-9)
    assert np.all(p.solid_fraction.value[1:] > 0)


def test_vtk_round_trip_gives_the_same_statistics(prescribed_run, tmp_path):
    frames, res = prescribed_run
    # direct, in memory, from the frames as generated (no file)
    grid = base_grid(H, 3.3e-4, (10, 100))
    b = equal_binning(grid, 10)
    direct = sum(b.aggregate(snapshot_sums(f, grid).moments, axis=0) for f in frames)
    uv_direct = fluctuation_moments(direct)["uv"]
    c_direct = correlation_coefficient(direct)
    p = res.binnings["bins10"].profiles
    # positions are float32 in the VTK files: heights move by < 1e-9 m, no particle changes bin here
    np.testing.assert_allclose(p.uv.value[1:], uv_direct[1:], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(p.C.value[1:], c_direct[1:], rtol=1e-6)
    np.testing.assert_array_equal(p.samples.value, direct[:, 0])
    # and a single write -> read keeps every field
    from orchestrator.output.particles import write_particles

    write_particles(tmp_path / "particles_0.vtp", frames[0])
    back = read_particles(tmp_path / "particles_0.vtp")
    np.testing.assert_allclose(back.velocity_m_s, frames[0].velocity_m_s)
    np.testing.assert_allclose(back.position_m, frames[0].position_m, atol=1e-8)
    np.testing.assert_allclose(back.mass_kg, frames[0].mass_kg)


def test_surface_found_at_the_top_of_the_bed(prescribed_run):
    _, res = prescribed_run
    y_s = res.surface.height_m
    # lattice rows every d up to 3 mm: the half-bulk crossing lies within one diameter of the top row
    top_row = lattice_bed(L, BED_TOP)[:, 1].max()
    assert top_row - 3.3e-4 < y_s < top_row + 2 * 3.3e-4
    h = res.binnings["bins10"].height_m
    assert h[0] < 0 < h[1]


def test_binnings_are_consistent(prescribed_run):
    """Summing the 100-bin sample counts in tens gives the 10-bin counts (one pass serves all binnings)."""
    _, res = prescribed_run
    n100 = res.binnings["bins100"].profiles.samples.value
    n10 = res.binnings["bins10"].profiles.samples.value
    np.testing.assert_array_equal(n100.reshape(10, 10).sum(axis=1), n10)
