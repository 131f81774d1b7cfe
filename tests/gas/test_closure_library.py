"""libsandTurbulenceModels, the library of the bed closures, in a stock solver.

Debian's pimpleFoam (OpenFOAM v1912) runs the clear-air channel (periodic x, smooth wall at
y = 0, constant top stress) with ``libs ("libsandTurbulenceModels.so");`` in its controlDict
and ``RASModel bedMixingLength;`` (solid-fraction form). pimpleFoam has no gas fraction field,
so the model takes clear air: l = kappa y at every cell centre, Prandtl's length. Checked:
the log shows the library opened and the model selected (and, without the ``libs`` entry,
pimpleFoam does not know the model); the written length is kappa y; nu_t > 0 in the flow; the
steady wind increases with height, carries the imposed stress and has the log-law slope
u*/kappa of the project's other clear-air tests. twoPhaseKEpsilon runs from the library too,
without damping (no particles). The build's stamp covers both source trees.
"""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from .gas_scenes import gas_scene
from orchestrator.errors import SolverFailed
from orchestrator.gas import GasSolver, SolverControls, case_options
from orchestrator.gas.clear_air import start_fields
from orchestrator.gas.closure import KAPPA
from orchestrator.gas.foamio import read_internal_field
from orchestrator.gas.profile import (
    CLOSURE_LIBRARY,
    app_source_dir,
    cache_dir,
    library_source_dir,
    source_hash,
)

U_STAR, RHO, MU, H = 0.5, 1.2, 1.785e-5, 0.1
LIBS_LINE = f'libs            ("{CLOSURE_LIBRARY}");'
pytestmark = pytest.mark.solver

PSEUDO = SolverControls(n_outer=3, n_correctors=2, p_solver="PCG")
"""as the clear-air run: outer correctors for the large steps, PCG for an exactly 1D flow"""


def channel():
    """40 rows graded 20:1 towards the wall: the thin first row carries the wall stress by
    viscosity (nu_t = 0 on the wall) and lets the profile settle within a few seconds."""
    s = gas_scene(turbulence="mixing-length", u_star=U_STAR, cells_x=1, cells_y=40, height_y=H, grading_y=20.0,
                  density=RHO, viscosity=MU)
    return s.model_copy(update={"gas": s.gas.model_copy(update={"mixing_length": "solid-fraction"})})


def pimple_case(tmp_path, profile, *, dt, end, writes):
    s = channel()
    opts = case_options(s, "standalone", delta_t=dt, end_time=end, write_interval=end / writes, log_interval=1,
                        solver=PSEUDO, application="pimpleFoam")
    # the smooth-wall log law 20 % low: the solver must get there itself
    g = GasSolver(s, profile, options=opts, fields=start_fields(s))
    g.write_input(tmp_path)
    return g


def test_stock_pimplefoam_runs_bed_mixing_length_from_the_library(tmp_path, profile):
    g = pimple_case(tmp_path / "run", profile, dt=5e-3, end=8.0, writes=8)
    control = (g.case / "system" / "controlDict").read_text()
    assert LIBS_LINE in control, "a stock solver's controlDict names the library of its bed closure"
    g.run_tool("pimpleFoam", ["-debug-switch", "dlLibraryTable=1"])
    log = (g.case / "log.pimpleFoam").read_text()

    opened = re.search(rf'Opened "?{re.escape(CLOSURE_LIBRARY)}"? resulting in handle (\S+)', log)
    assert opened and int(opened.group(1), 16) != 0, "pimpleFoam did not open the library"
    assert "Could not load" not in log
    assert "Selecting RAS turbulence model bedMixingLength" in log
    assert "bedMixingLengthCoeffs" in log and "bedColumns: 1 columns of 40 cells" in log
    assert "bedMixingLength: no gas fraction field alpha" in log and "clear air, alpha = 1" in log
    assert "FOAM FATAL" not in log and "\nEnd\n" in log

    res = g.read_results(tmp_path / "run")
    assert res.time == pytest.approx(8.0)
    prev = g.read_results(tmp_path / "run", res.times[-2])
    tdir = g.case / f"{res.time:g}"
    mesh = res.mesh
    y = mesh.y_centres
    length = mesh.by_rows(read_internal_field(tdir / "mixingLength", mesh.n_cells))
    nut = mesh.by_rows(read_internal_field(tdir / "nut", mesh.n_cells))
    u, u_prev = mesh.by_rows(res.U[:, 0]), mesh.by_rows(prev.U[:, 0])

    np.testing.assert_allclose(length, KAPPA * y, rtol=1e-9)
    assert np.all(nut > 0) and nut.max() > 100 * MU / RHO, "the closure makes the flow turbulent"
    assert np.all(np.diff(u) > 0), "the wind increases with height"
    change = np.abs(u - u_prev).max() / np.abs(u).max()
    assert change < 1e-3, f"not steady: the profile changed by {change:.2e} over the last interval"

    # total stress rho (nu + nu_t) dU/dy on the interior faces, nu_t interpolated as the solver does
    yf = mesh.y_edges[1:-1]
    w = (yf - y[:-1]) / np.diff(y)
    nu_eff_f = MU / RHO + (1 - w) * nut[:-1] + w * nut[1:]
    stress = RHO * nu_eff_f * np.diff(u) / np.diff(y)
    tau = RHO * U_STAR**2
    sel = (y > 0.2 * H) & (y < 0.9 * H)
    slope = np.polyfit(np.log(y[sel]), u[sel], 1)[0]
    print(f"MEASURED pimpleFoam + bedMixingLength: change {change:.1e}, max |stress/tau - 1|"
          f" {np.abs(stress / tau - 1).max():.2e}, u*_fit = kappa x slope = {KAPPA * slope:.4f} m/s (imposed {U_STAR})")
    np.testing.assert_allclose(stress, tau, rtol=0.02)
    assert KAPPA * slope == pytest.approx(U_STAR, rel=0.05)


def test_without_the_libs_entry_pimplefoam_does_not_know_the_model(tmp_path, profile):
    g = pimple_case(tmp_path / "run", profile, dt=5e-3, end=5e-3, writes=1)
    path = g.case / "system" / "controlDict"
    path.write_text(path.read_text().replace(LIBS_LINE, ""))
    with pytest.raises(SolverFailed):
        g.run_tool("pimpleFoam", [])
    log = (g.case / "log.pimpleFoam").read_text()
    assert "Unknown RASModel type bedMixingLength" in log


def test_stock_pimplefoam_runs_two_phase_k_epsilon_without_particles(tmp_path, profile):
    """twoPhaseKEpsilon from the library under pimpleFoam: no alpha, no Ksl, so no damping; k-epsilon
    keeps the flow turbulent and the wind increasing with height over a few steps."""
    s = gas_scene(turbulence="k-epsilon-two-phase", u_star=U_STAR, cells_x=1, cells_y=40, height_y=H, density=RHO,
                  viscosity=MU)
    opts = case_options(s, "standalone", delta_t=1e-3, end_time=0.02, write_interval=0.02, log_interval=1,
                        solver=PSEUDO, application="pimpleFoam")
    g = GasSolver(s, profile, options=opts, fields=start_fields(s))
    g.write_input(tmp_path / "run")
    assert LIBS_LINE in (g.case / "system" / "controlDict").read_text()
    g.run_tool("pimpleFoam", [])
    log = (g.case / "log.pimpleFoam").read_text()
    assert "Selecting RAS turbulence model twoPhaseKEpsilon" in log and "Could not load" not in log
    assert "twoPhaseKEpsilon: no fields alpha and Ksl" in log and "no drag damping" in log
    res = g.read_results(tmp_path / "run")
    assert res.time == pytest.approx(0.02)
    nut = read_internal_field(g.case / f"{res.time:g}" / "nut", res.mesh.n_cells)
    assert np.all(res.k > 0) and np.all(nut > 0)
    assert np.all(np.diff(res.mesh.by_rows(res.U[:, 0])) > 0)


def test_profile_puts_the_library_on_the_library_path(profile):
    lib_dir = profile.library_dirs[0]
    assert (lib_dir / CLOSURE_LIBRARY).is_file()
    assert profile.env()["LD_LIBRARY_PATH"].split(":")[0] == str(lib_dir)


def test_stamp_covers_the_library_and_the_application(tmp_path, profile):
    lib, app = library_source_dir(), app_source_dir()
    assert lib is not None and app is not None
    if profile.sandfoam == cache_dir() / "bin" / "sandFoam":
        assert (cache_dir() / "bin" / "sandFoam.sha256").read_text().strip() == source_hash(lib, app)
    base = source_hash(lib, app)
    for tree, name in ((lib, "bedMixingLength.C"), (app, "sandFoam.C")):
        copy = tmp_path / tree.name
        shutil.copytree(tree, copy)
        (copy / name).write_text((copy / name).read_text() + "\n")
        changed = source_hash(copy, app) if tree == lib else source_hash(lib, copy)
        assert changed != base, f"a change of {tree.name}/{name} must rebuild"
        shutil.rmtree(copy)
