"""The watchdog's checks on synthetic states: each failure names step, time, quantity, particle or cell."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.checks.census import ParticleCensus

from orchestrator.scene.contact_theory import characteristic_impact_speed_m_s
from orchestrator.coupling.voidfraction import void_fraction
from orchestrator.errors import SolverFailed
from orchestrator.inputs.mesh import block_mesh
from orchestrator.gas.solver import GasState
from orchestrator.scene import scene_from_dict
from orchestrator.stability.cases import dense_overlap, hex_bed
from orchestrator.runtime.watchdog import Watchdog
from orchestrator.checks.bounds import GAS_SPEED_FACTOR, SPEED_FACTOR, elastic_energy_j, initial_overlap_findings, max_overlap_fraction, release_speed_m_s, speed_bound_m_s

from .scenes import bed


@pytest.fixture
def scene():
    return scene_from_dict(bed())


def _state(scene):
    from orchestrator.initial.placement import initial_state

    st = initial_state(scene)
    return np.arange(1, scene.particles.count + 1), st.position_m.copy(), st.velocity_m_s.copy()


def test_speed_bound_is_a_multiple_of_the_largest_reachable_speed(scene):
    v = characteristic_impact_speed_m_s(scene)
    assert v == pytest.approx(3 * 3.5)  # 3 u* dominates free fall over 4 cm
    assert speed_bound_m_s(scene) == pytest.approx(SPEED_FACTOR * v)
    w = Watchdog(scene)
    assert w.gas_speed_bound == pytest.approx(GAS_SPEED_FACTOR * 30 * 3.5)  # 10 x the log-law bound 30 u*


def test_good_state_passes_and_is_recorded(scene):
    w = Watchdog(scene)
    ids, x, v = _state(scene)
    v[7] = [1.0, 2.0, 0.0]
    w.check_particles(3, 6e-5, ids, x, v)
    assert w.report.max_speed_m_s == pytest.approx(np.sqrt(5.0))
    assert w.report.max_speed_particle == 8


def test_nan_velocity_names_step_time_particle(scene):
    w = Watchdog(scene)
    ids, x, v = _state(scene)
    v[41, 1] = np.nan
    with pytest.raises(SolverFailed) as info:
        w.check_particles(12, 2.4e-4, ids, x, v, solver="LIGGGHTS")
    msg = str(info.value)
    assert msg.startswith("LIGGGHTS failed: fluid step 12 (t = 0.00024 s)")
    assert "particle 42 has a non-finite velocity" in msg and "blew up" in msg


def test_inf_position_is_caught(scene):
    w = Watchdog(scene)
    ids, x, v = _state(scene)
    x[3, 0] = np.inf
    with pytest.raises(SolverFailed, match="particle 4 has a non-finite position"):
        w.check_particles(1, 2e-5, ids, x, v)


def test_too_fast_particle(scene):
    w = Watchdog(scene)
    ids, x, v = _state(scene)
    v[9, 0] = 1.01 * w.speed_bound
    with pytest.raises(SolverFailed) as info:
        w.check_particles(5, 1e-4, ids, x, v)
    msg = str(info.value)
    assert "particle 10 moves at" in msg and f"bound {w.speed_bound:.4g} m/s" in msg
    assert "fluid step 5" in msg and "unresolved contact" in msg


def test_lost_particle_by_count_and_by_box(scene):
    w = Watchdog(scene)
    ids, x, v = _state(scene)
    with pytest.raises(SolverFailed, match=r"particles lost: 150 at start, 149 now \(1 lost\)"):
        w.check_particles(2, 4e-5, ids[:-1], x[:-1], v[:-1])
    x[20, 1] = -1e-3
    with pytest.raises(SolverFailed, match=r"particle 21 was lost: y = -0.001 m is outside the box"):
        w.check_particles(2, 4e-5, ids, x, v)


def test_non_finite_force(scene):
    w = Watchdog(scene)
    n = w.n0
    ids = np.arange(1, n + 1)
    x = np.full((n, 3), 0.01)
    f = np.zeros((n, 3))
    f[99, 2] = np.inf
    f[120, 0] = np.nan
    census = ParticleCensus.of(ids[::-1], x, np.zeros((n, 3)), [], w.speed_bound, force=f[::-1])
    with pytest.raises(SolverFailed, match=r"drag force on particle 100 is not finite \(\[0.0, 0.0, inf\]\)"):
        w.check_census(8, 1.6e-4, census)


def _gas(n, **over):
    base = dict(step=1, time=2e-5, U=np.zeros((n, 3)), p=np.zeros(n), nu_eff=np.full(n, 1.5e-5),
                k=np.full(n, 1e-3), epsilon=np.full(n, 1e-2), turbulent=True)
    base.update(over)
    return GasState(**base)


def test_gas_divergence_is_caught_with_the_cell(scene):
    mesh = block_mesh(scene)
    n = mesh.n_cells
    w = Watchdog(scene, mesh=mesh)
    w.check_gas(1, 2e-5, _gas(n))
    U = np.zeros((n, 3))
    U[5, 0] = np.nan
    with pytest.raises(SolverFailed) as info:
        w.check_gas(4, 8e-5, _gas(n, U=U))
    msg = str(info.value)
    assert msg.startswith("sandFoam failed: fluid step 4 (t = 8e-05 s): U is not finite in cell 5 (centre x =")
    U[5, 0] = 2 * w.gas_speed_bound
    with pytest.raises(SolverFailed, match="gas speed .* in cell 5 .* above the bound"):
        w.check_gas(4, 8e-5, _gas(n, U=U))
    k = np.full(n, 1e-3)
    k[7] = -1.0
    with pytest.raises(SolverFailed, match="k = -1 < 0 in cell 7"):
        w.check_gas(4, 8e-5, _gas(n, k=k))
    k[7] = 2 * w.gas_speed_bound**2
    with pytest.raises(SolverFailed, match="turbulent kinetic energy"):
        w.check_gas(4, 8e-5, _gas(n, k=k))


def test_gas_log_scan_counts_bounding_and_fails_on_fatal(scene, tmp_path):
    log = tmp_path / "log.sandFoam"
    log.write_text("Time = 1\nbounding k, min: -1e-9 max: 1 average: 0.1\nbounding epsilon, min: -2\n")
    mesh = block_mesh(scene)
    w = Watchdog(scene, tmp_path, mesh=mesh, gas_log=log)
    w.check_gas(1, 2e-5, _gas(mesh.n_cells))
    assert w.report.gas_bounding_lines == 2
    with open(log, "a") as fh:
        fh.write("Time = 2\n--> FOAM FATAL ERROR: \nMaximum number of iterations exceeded\n")
    with pytest.raises(SolverFailed) as info:
        w.check_gas(2, 4e-5, _gas(mesh.n_cells))
    assert "FOAM FATAL" in str(info.value) and "last lines of log.sandFoam" in str(info.value)


def test_void_fraction_bound_is_counted_not_an_error(scene):
    data = bed()
    data["coupling"]["alpha_min"] = 0.9
    sc = scene_from_dict(data)
    mesh = block_mesh(sc)
    ids, x, v = _state(sc)
    vf = void_fraction(mesh, x, sc.particles.radius_m, alpha_min=0.9)
    assert vf.bounded_cells > 0
    w = Watchdog(sc, mesh=mesh)
    w.check_void_fraction(3, 6e-5, vf, 0.9)
    assert w.report.bounded_cells_max == vf.bounded_cells and w.report.bounded_cells_step == 3
    assert all(raw < 0.9 for _, raw in w.report.bounded_cell_examples)


def test_void_fraction_outside_bounds_fails(scene):
    mesh = block_mesh(scene)
    ids, x, v = _state(scene)
    vf = void_fraction(mesh, x, scene.particles.radius_m)
    alpha = vf.alpha.copy()
    alpha[2] = np.nan
    bad = type(vf)(alpha, vf.solid_volume, vf.cell_of_particle, vf.bounded_cells)
    with pytest.raises(SolverFailed, match=r"alpha_f = nan in cell 2 .* outside \[alpha_min = 0.3, 1\]"):
        Watchdog(scene, mesh=mesh).check_void_fraction(1, 2e-5, bad, 0.3)


def test_initial_overlap_findings_and_release_speed():
    ok = scene_from_dict(dense_overlap(0.10))
    found = initial_overlap_findings(ok)
    assert [f.level for f in found] == ["warning"] and found[0].code == "initial-overlap"
    assert "0.100 d" in found[0].message
    # the release speed of a 10% overlap with kn = 1500 N/m: delta sqrt(kn / m_eff)
    m_eff = ok.particles.mass_kg / 2
    assert release_speed_m_s(ok, 0.1 * 3.3e-4) == pytest.approx(0.1 * 3.3e-4 * np.sqrt(1500 / m_eff))
    assert speed_bound_m_s(ok) >= SPEED_FACTOR * release_speed_m_s(ok, 0.1 * 3.3e-4) * 0.999
    bad = scene_from_dict(dense_overlap(0.40, "too-dense"))
    found = initial_overlap_findings(bad)
    assert [f.level for f in found] == ["error"] and "refused above 0.25 d" in found[0].message


def test_overlap_and_elastic_energy_closed_forms():
    data = dense_overlap(0.10)
    data["particles"]["explicit"] = [{"position_m": [0.001, 0.001, 0.0]},
                                     {"position_m": [0.001 + 0.8 * 3.3e-4, 0.001, 0.0]}]
    data["particles"]["count"] = 2
    sc = scene_from_dict(data)
    pos = np.array([[0.001, 0.001, 0.0], [0.001 + 0.8 * 3.3e-4, 0.001, 0.0]])
    assert max_overlap_fraction(sc, pos) == pytest.approx(0.2)
    assert elastic_energy_j(sc, pos) == pytest.approx(0.5 * 1500 * (0.2 * 3.3e-4) ** 2)
    # across the periodic x boundary
    lx = sc.domain.length_x_m
    pos2 = np.array([[1e-5, 0.001, 0.0], [lx - 0.9 * 3.3e-4 + 1e-5, 0.001, 0.0]])
    assert max_overlap_fraction(sc, pos2) == pytest.approx(0.1)


def test_hex_bed_touches_without_overlap():
    data = dense_overlap(0.0)
    data["particles"]["explicit"] = hex_bed(3, 10, spacing=1.0 + 1e-9)
    data["particles"]["count"] = 30
    data["domain"]["length_x_m"] = 10 * 3.3e-4 * (1 + 1e-9)
    sc = scene_from_dict(data)
    pos = np.array([e["position_m"] for e in data["particles"]["explicit"]])
    assert max_overlap_fraction(sc, pos) < 1e-6
