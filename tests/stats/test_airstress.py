"""Air shear stress from synthetic OpenFOAM fields (linear and log-law U), and the stress balance."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.gas.closure import log_law_kappa
from orchestrator.scene import scene_from_dict
from orchestrator.stats import Options, analyse, load_run, sample_run
from orchestrator.stats.airstress import air_row, gas_grid
from orchestrator.gas.foamio import read_internal_field as read_field, write_field
from orchestrator.stats.pipeline import grid_for

from .synth import frame, lattice_bed, scene_dict, write_run

L, H = 0.02, 0.1
RHO_F = 1.2
USTAR = 0.5
KAPPA = log_law_kappa("k-epsilon")  # the synthetic wind is the log layer of the scene's k-epsilon closure (0.433)
Y0 = 1e-4


def gas_section(nx=2, ny=40, grading=1.0, turbulence="k-epsilon"):
    return {"density_kg_m3": RHO_F, "viscosity_pa_s": 1.785e-5, "turbulence": turbulence,
            "top_shear_stress_pa": RHO_F * USTAR**2, "mesh": {"cells_x": nx, "cells_y": ny, "grading_y": grading}}


def cell_y(scene):
    g = gas_grid(scene)
    return np.tile(np.repeat(g.y_centres, g.nx), g.nz), g


def test_linear_profile_with_nut_is_exact(tmp_path):
    scene = scene_from_dict(scene_dict(L, H, gas=gas_section(ny=25, grading=4.0)))
    y, g = cell_y(scene)
    a, nut = 30.0, 2e-3
    U = np.column_stack([a * y, np.zeros_like(y), np.zeros_like(y)])
    write_field(tmp_path / "U", "U", U)
    write_field(tmp_path / "nut", "nut", np.array(nut), n_cells=g.n_cells)  # uniform
    alpha = 0.6 + 0.4 * y / H
    write_field(tmp_path / "alpha", "alpha", alpha)
    row = air_row(tmp_path, 0.1, scene, g)
    nu = 1.785e-5 / RHO_F
    alpha_f = 0.6 + 0.4 * g.y_faces / H  # linear in y: face interpolation is exact
    np.testing.assert_allclose(row.tau_faces, RHO_F * alpha_f * (nu + nut) * a, rtol=1e-9)
    assert row.viscosity_source == "nu + nut" and row.alpha_source == "alpha"


def test_reader_forms_agree_with_the_gas_package(tmp_path):
    vals = np.linspace(0, 1, 7)
    write_field(tmp_path / "s", "s", vals)
    write_field(tmp_path / "v", "v", np.column_stack([vals, -vals, 2 * vals]))
    write_field(tmp_path / "u", "u", np.array([1.0, 2.0, 3.0]), n_cells=7)
    np.testing.assert_allclose(read_field(tmp_path / "s", 7), vals)
    np.testing.assert_allclose(read_field(tmp_path / "v", 7)[:, 2], 2 * vals)
    np.testing.assert_allclose(read_field(tmp_path / "u", 7), np.tile([1.0, 2.0, 3.0], (7, 1)))
    from orchestrator.gas.foamio import read_internal_field

    for name in ("s", "v", "u"):
        np.testing.assert_allclose(read_field(tmp_path / name, 7), read_internal_field(tmp_path / name, 7))


@pytest.fixture(scope="module")
def loglaw_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("loglaw")
    sd = scene_dict(L, H, duration=0.2, interval=0.01, gas=gas_section())
    scene = scene_from_dict(sd)
    bed = lattice_bed(L, 0.002)
    frames = [frame(1000 * s, bed, np.zeros_like(bed)) for s in range(11)]
    write_run(d, sd, frames)
    y, g = cell_y(scene)
    for s in range(1, 11):
        tdir = d / "gas" / f"{0.01 * s:g}"
        U = np.column_stack([USTAR / KAPPA * np.log(y / Y0), np.zeros_like(y), np.zeros_like(y)])
        write_field(tdir / "U", "U", U)
        write_field(tdir / "nuEff", "nuEff", KAPPA * USTAR * y)  # mixing length: tau = rho u*^2 exactly
    run = load_run(d)
    opts = Options(bins=100, replicates=200)
    sample_run(run, d / "stats.h5", grid_for(run, opts))
    return g, analyse(d / "stats.h5", run, (0.0, 0.2), opts), d


def test_log_law_gives_the_imposed_stress(loglaw_run):
    g, res, _ = loglaw_run
    gas = res.gas
    assert gas.present and gas.times == 10 and gas.alpha_source.startswith("absent")
    tau = gas.air_stress.value
    far = gas.y_faces_m > 5 * (H / 40)
    # d ln y / dy by differences at the face: error (dy/y)^2/12, < 0.3 % above 5 cells
    np.testing.assert_allclose(tau[far], RHO_F * USTAR**2, rtol=3e-3)


def test_stress_balance_closes_for_clear_gas_over_a_resting_bed(loglaw_run):
    _, res, _ = loglaw_run
    b = res.binnings["bins100"]
    imposed = RHO_F * USTAR**2
    assert res.gas.imposed_pa == pytest.approx(imposed)
    np.testing.assert_array_equal(b.profiles.reynolds_stress.value, 0.0)
    bal = b.balance["above_bed"]
    # below the first gas faces the stress is the clamped value of the first face (10 % off by ln 3): rms small
    assert bal.rms_pa.value < 0.03 * imposed
    assert bal.max_abs_pa.value < 0.12 * imposed
    assert np.isfinite(b.profiles.residual.value).all()


def test_report_of_a_run_with_gas_draws_the_gas_figures(loglaw_run, tmp_path):
    from orchestrator.report.cli import build_report

    _, _, run_dir = loglaw_run
    rep = build_report(run_dir, window=(0.0, 0.2), bins=100, out=tmp_path, replicates=100)
    figs = {f.number: f for f in rep["figures"]}
    assert not any(f.placeholder for f in figs.values())
    for n in ("7", "8", "11"):
        assert (tmp_path / figs[n].file).stat().st_size > 10_000
    html = (tmp_path / "report.html").read_text()
    assert "Imposed top stress 0.3 Pa" in html and "above_bed" in html
    assert "Wind above the bed as a log law" in html and "u* 0.5" in html
    assert "kappa = 0.4327 from the log layer of the &#39;k-epsilon&#39; closure" in html
    md = (tmp_path / "findings.md").read_text()
    assert "Wind above the bed as a log law: u* 0.5 m/s" in md and "kappa = 0.4327" in md and "'k-epsilon'" in md
    assert (tmp_path / "air_stress_faces.csv").is_file()


def test_log_law_fit_of_the_window_mean_wind(loglaw_run):
    """The synthetic wind is u*/kappa ln(y / Y0) from y = 0: the fit finds u*, Y0 and its origin at the wall."""
    _, res, _ = loglaw_run
    fit = res.gas.log_law
    y_s = res.surface.height_m
    assert fit.u_star_m_s.value == pytest.approx(USTAR, rel=0.01)
    assert fit.z0_m.value == pytest.approx(Y0, rel=0.05)
    assert fit.origin_depth_m.value == pytest.approx(y_s, abs=0.05 * y_s)
    assert fit.imposed_u_star_m_s == pytest.approx(USTAR)
    assert fit.rows > 5 and fit.rms_m_s < 0.01 * USTAR
    assert fit.kappa == KAPPA and fit.turbulence == "k-epsilon"
    assert "kappa = 0.4327 from the log layer of the 'k-epsilon' closure" in fit.method
