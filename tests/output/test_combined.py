"""``particles-and-gas.pvd``: grains and gas paired by time in one ParaView file, read back by VTK."""

from __future__ import annotations

import json

import numpy as np
import pytest
import pyvista as pv

from orchestrator.errors import ResultReadError
from orchestrator.output.combined import gas_series, pair_times, write_particles_and_gas
from orchestrator.output.particles import write_particles

from .paraview_files import collection_rows
from .test_incomplete import frame


def test_pairs_each_snapshot_with_the_gas_of_its_time():
    particles = [(0.0, "p0"), (0.01, "p1"), (0.02, "p2")]
    gas = [(0.0, "g0"), (0.010000000000004, "g1"), (0.015, "g15")]
    assert pair_times(particles, gas, 1e-5) == [(0.0, "p0", "g0"), (0.01, "p1", "g1"), (0.02, "p2", None)]
    assert pair_times(particles, [], 1e-5) == [(0.0, "p0", None), (0.01, "p1", None), (0.02, "p2", None)]


def _gas_vtk(run, times):
    """A gas/VTK folder as foamToVTK lays it out: gas_<i>.vtm over its cells, and the series."""
    vtk = run / "gas" / "VTK"
    vtk.mkdir(parents=True)
    for i, t in enumerate(times):
        grid = pv.ImageData(dimensions=(4, 3, 2)).cast_to_unstructured_grid()
        grid.cell_data["U"] = np.full((grid.n_cells, 3), t)
        pv.MultiBlock({"internal": grid}).save(vtk / f"gas_{i}.vtm")
    files = [{"name": f"gas_{i}.vtm", "time": t} for i, t in enumerate(times)]
    (vtk / "gas.vtm.series").write_text(json.dumps({"file-series-version": "1.0", "files": files}))


def test_the_file_opens_grains_and_gas_at_each_time(tmp_path):
    run = tmp_path / "run"
    snaps = []
    for step in (0, 100, 200):
        path = run / "post" / f"particles_{step}.vtp"
        write_particles(path, frame(10 + step // 100))
        snaps.append((step * 1e-4, path))
    _gas_vtk(run, [0.0, 0.01, 0.015])
    pvd = write_particles_and_gas(run, snaps, 5e-6)
    assert pvd == run / "particles-and-gas.pvd"
    rows = collection_rows(pvd)
    assert [(r["time"], r["name"], r["path"].name) for r in rows] == [
        (0.0, "particles", "particles_0.vtp"), (0.0, "gas", "gas_0.vtm"),
        (0.01, "particles", "particles_100.vtp"), (0.01, "gas", "gas_1.vtm"),
        (0.02, "particles", "particles_200.vtp")]
    reader = pv.get_reader(str(pvd))
    assert list(reader.time_values) == [0.0, 0.01, 0.02]
    reader.set_active_time_value(0.01)
    both = reader.read()
    assert both.n_blocks == 2
    assert both[0].n_points == 11
    assert both[1][0].n_cells == 6 and np.all(both[1][0].cell_data["U"] == 0.01)
    reader.set_active_time_value(0.02)
    assert reader.read()[0].n_points == 12


@pytest.mark.parametrize("text, says", [
    ("{", "cannot read foamToVTK's time series"),
    ('{"files": [{"name": "gas_0.vtm"}]}', "KeyError('time')"),
    ('{"files": [{"name": "gas_0.vtm", "time": "nan"}]}', "time nan is not a number"),
])
def test_a_bad_series_is_a_read_error_naming_it(tmp_path, text, says):
    path = tmp_path / "gas.vtm.series"
    path.write_text(text)
    with pytest.raises(ResultReadError) as err:
        gas_series(path)
    assert str(err.value).startswith(f"{path}: ") and says in str(err.value)
