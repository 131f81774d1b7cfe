"""The cell lookup finds exactly the cell a binary search finds, on every kind of axis the meshes have."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.coupling.interpolation import interpolate
from orchestrator.inputs.locate import AxisLocator
from orchestrator.inputs.mesh import BlockMesh, block_mesh, graded_edges
from orchestrator.scene import load_scene


def _binary_search(edges, coords):
    return np.clip(np.searchsorted(edges, coords, side="right") - 1, 0, len(edges) - 2)


def _axes():
    return {
        "uniform": np.linspace(0.0, 0.03, 7),
        "graded 40": graded_edges(0.1, 40, 40.0),
        "graded 1/40": graded_edges(0.1, 40, 1.0 / 40.0),
        "one cell": np.array([0.0, 3.3e-4]),
        "shifted": np.linspace(-0.2, 0.7, 31),
    }


@pytest.mark.parametrize("name", sorted(_axes()))
def test_lookup_matches_the_binary_search(name):
    edges = _axes()[name]
    rng = np.random.default_rng(7)
    span = edges[-1] - edges[0]
    coords = np.concatenate([
        rng.uniform(edges[0] - 0.1 * span, edges[-1] + 0.1 * span, 20000),
        edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf),  # on and beside every face
        [-np.inf, np.inf, -1e300, 1e300],
    ])
    assert np.array_equal(AxisLocator(edges).cells(coords), _binary_search(edges, coords))


def test_the_scenes_meshes_and_the_interpolation_lattice():
    """The two-section y axis of a bed zone (uniform rows, then graded) and the periodic centre
    lattice of linear interpolation give the binary search's cells; interpolating a linear field
    in y reproduces it between the first and last centres."""
    for case in ("cases/wind-tunnel/cloud.toml", "cases/seed-2010", "cases/wind-tunnel/cloud-3d.toml"):
        mesh = block_mesh(load_scene(case))
        rng = np.random.default_rng(11)
        for edges, locator in zip((mesh.x_edges, mesh.y_edges, mesh.z_edges), mesh.locators):
            c = rng.uniform(edges[0], edges[-1], 5000)
            assert np.array_equal(locator.cells(c), _binary_search(edges, c)), case
        n = 4000
        x = np.column_stack([rng.uniform(-0.01, 0.05, n), rng.uniform(0, mesh.y_edges[-1], n),
                             rng.uniform(mesh.z_edges[0], mesh.z_edges[-1], n)])
        u = np.zeros((mesh.n_cells, 3))
        u[:, 0] = mesh.centres()[:, 1] * 50.0
        u[:, 2] = mesh.centres()[:, 1] * 20.0 + mesh.centres()[:, 2] * 30.0  # bilinear in y and z
        yc = mesh.y_centres
        zc = 0.5 * (mesh.z_edges[1:] + mesh.z_edges[:-1])
        inside = (x[:, 1] >= yc[0]) & (x[:, 1] <= yc[-1])
        got = interpolate(mesh, u, x, "linear", np.zeros(n, int))
        assert np.allclose(got[inside, 0], 50.0 * x[inside, 1], rtol=1e-12, atol=1e-15), case
        z_in = inside & (x[:, 2] >= zc[0]) & (x[:, 2] <= zc[-1]) if mesh.nz > 1 else inside
        z_at = x[:, 2] if mesh.nz > 1 else np.full(n, zc[0])
        assert np.allclose(got[z_in, 2], 20.0 * x[z_in, 1] + 30.0 * z_at[z_in], rtol=1e-12, atol=1e-15), case


def test_nan_goes_to_the_first_cell_and_bad_faces_are_refused():
    loc = AxisLocator(np.linspace(0, 1, 5))
    assert loc.cells(np.array([np.nan]))[0] == 0
    with pytest.raises(ValueError, match="increasing"):
        AxisLocator(np.array([0.0, 1.0, 1.0]))


def test_a_mesh_keeps_its_lookups():
    mesh = BlockMesh(2, 3, 1, np.linspace(0, 1, 3), np.linspace(0, 1, 4), np.array([0.0, 1.0]))
    assert mesh.locators is mesh.locators
