"""A 2D coupled run stays exactly in its plane.

An out-of-plane velocity of 1e-17 m/s is enough: a sheared layer of spheres buckles, the
seed grows exponentially and within 0.1 s the one-layer bed stacks into a 3D packing (seen
when blockMesh wrote the graded mesh with 17 digits, whose tilted faces gave the gas a z
velocity). The quickstart's mesh (6 x 40, graded 8x) showed it after ten fluid steps; here
every particle z and every gas U_z must stay exactly zero.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from orchestrator.coupling.coupler import in_plane
from orchestrator.run.coupled import run_coupled
from orchestrator.gas.foamio import read_internal_field, time_dirs
from orchestrator.output.particles import iter_particles
from orchestrator.scene import scene_from_dict

from ..conftest import case_dict


@pytest.mark.solver
def test_quickstart_mesh_keeps_gas_and_grains_in_the_plane(tmp_path, liggghts_binary):
    data = copy.deepcopy(case_dict("quickstart"))
    data["time"]["duration_s"] = 0.002
    data["output"].update(particles_interval_s=0.0004, contacts=False)
    scene = scene_from_dict(data)
    run_coupled(scene, tmp_path, "liggghts")
    n_cells = scene.gas.mesh.cells_x * scene.gas.mesh.cells_y
    times = time_dirs(tmp_path / "gas")[1:]
    assert len(times) == 5
    for _, d in times:
        assert np.all(read_internal_field(d / "U", n_cells)[:, 2] == 0.0), d
    frames = list(iter_particles(tmp_path))
    assert len(frames) == 6
    for f in frames:
        assert np.all(f.position_m[:, 2] == 0.0) and np.all(f.velocity_m_s[:, 2] == 0.0), f.step


def test_in_plane_drops_only_the_z_component_in_2d():
    u = np.array([[1.0, 2.0, 1e-17], [3.0, -1.0, -2e-16]])
    assert np.array_equal(in_plane(u, True), [[1.0, 2.0, 0.0], [3.0, -1.0, 0.0]])
    assert in_plane(u, False) is u
    assert u[0, 2] == 1e-17  # the gas's own array is left alone
