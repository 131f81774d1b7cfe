"""The report's profiles as a VTK polyline (meshio) read back by an independent reader (VTK via PyVista)."""

from __future__ import annotations

import numpy as np
import pyvista as pv

from orchestrator.report.tables import write_vtk_profile


def test_a_profile_opens_in_vtk_with_its_heights_and_columns(tmp_path):
    h = np.linspace(0.0, 0.01, 11)
    cols = {"height_m": h, "air_stress [Pa]": 0.3 * np.exp(-h / 0.003), "air_stress_p16": np.full(11, np.nan)}
    path = tmp_path / "profiles_equal.vtu"
    write_vtk_profile(path, h, cols)
    grid = pv.read(str(path))
    assert grid.n_points == 11 and grid.n_cells == 10
    np.testing.assert_allclose(grid.points[:, 1], h)
    np.testing.assert_allclose(grid.point_data["air_stress"], cols["air_stress [Pa]"])
    assert np.isnan(grid.point_data["air_stress_p16"]).all()
    assert not list(tmp_path.glob(".*"))  # no temporary file left
