"""The reference DEM alone against closed forms and invariants (fast, no LIGGGHTS)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from orchestrator.validation.compare import bounce_flights, collision_closed_form, measure_collision, normal_impact_integrals, tangential_impact
from orchestrator.scene.contact_theory import hertz_damped_collision
from orchestrator.dem.reference import ReferenceDem, ReferenceEngine
from orchestrator.errors import SolverFailed
from orchestrator.output.contacts import contact_files, read_contacts
from orchestrator.output.particles import iter_particles, particle_files, read_particles
from orchestrator.scene import load_scene
from orchestrator.scene.model import Scene

from ...conftest import CASES


def _scene(case: str, **changes) -> Scene:
    data = load_scene(CASES / case).model_dump()
    for path, value in changes.items():
        node = data
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return Scene.model_validate(data)


def _run(scene: Scene, tmp_path, **kw):
    solver = ReferenceDem(scene, **kw)
    run = tmp_path / "run"
    run.mkdir()
    solver.write_input(run)
    solver.execute(run)
    result = solver.read_results(run)
    return solver, run, result


def _collision(scene, tmp_path):
    _, run, _ = _run(scene, tmp_path)
    return measure_collision(list(iter_particles(run)), scene)


@pytest.mark.parametrize("case", ["binary-collision/scene.toml", "binary-collision/hooke.toml"])
def test_head_on_collision_matches_closed_form(case, tmp_path):
    scene = load_scene(CASES / case)
    m = _collision(scene, tmp_path)
    e_cf, tc_cf = collision_closed_form(scene, m.impact_speed_m_s)
    assert m.restitution == pytest.approx(e_cf, rel=0.005)
    assert m.contact_time_s == pytest.approx(tc_cf, rel=0.005)


def test_hertz_restitution_is_velocity_independent(tmp_path):
    scene = _scene("binary-collision/scene.toml")
    data = scene.model_dump()
    for p, v in zip(data["particles"]["explicit"], (2.0, -2.0)):
        p["velocity_m_s"] = [v, 0.0, 0.0]
    m = _collision(Scene.model_validate(data), tmp_path)
    assert m.restitution == pytest.approx(hertz_damped_collision(0.8)[0], rel=0.002)


def test_oblique_rebound_spin_matches_the_tangential_law(tmp_path):
    scene = load_scene(CASES / "binary-collision/oblique.toml")
    m = _collision(scene, tmp_path)
    p = scene.particles
    inertia = p.mass_kg * p.diameter_m**2 / 10
    slip = m.slip_at_impact_m_s
    tan = tangential_impact(scene, m.impact_speed_m_s, float(np.linalg.norm(slip)), inertia)
    axis = np.cross(m.normal_at_impact, slip / np.linalg.norm(slip))
    expected = m.spin_before_rad_s + tan["spin_change_rad_s"] * axis
    np.testing.assert_allclose(m.spin_after_rad_s[:, 2], expected[:, 2], rtol=0.005)
    # friction really acted: the spin dropped by about 44 %
    assert abs(m.spin_after_rad_s[0, 2]) < 0.6 * abs(m.spin_before_rad_s[0, 2])
    # restitution and contact time of the normal law survive the oblique, sliding impact
    e_cf, tc_cf = collision_closed_form(scene, m.impact_speed_m_s)
    assert m.restitution == pytest.approx(e_cf, rel=0.005)
    assert m.contact_time_s == pytest.approx(tc_cf, rel=0.005)


def test_elastic_collision_conserves_energy_and_momentum():
    scene = _scene("binary-collision/scene.toml", contact__restitution=1.0, contact__friction=0.0)
    eng = ReferenceEngine(scene)
    v0 = eng.velocities()
    m = scene.particles.mass_kg
    ke0 = sum(eng.kinetic_energy())
    p0 = m * v0.sum(axis=0)
    eng.step(scene.time.steps)
    v1 = eng.velocities()
    assert sum(eng.kinetic_energy()) == pytest.approx(ke0, rel=1e-6)
    np.testing.assert_allclose(m * v1.sum(axis=0), p0, atol=1e-12 * m)
    np.testing.assert_allclose(v1, -v0, rtol=1e-5)  # equal masses swap velocities


def test_bounce_apex_heights_follow_restitution(tmp_path):
    scene = _scene("bounce", time__duration_s=0.16)
    _, run, _ = _run(scene, tmp_path)
    flights = bounce_flights(list(iter_particles(run)), scene)
    assert len(flights) >= 3
    e = hertz_damped_collision(scene.contact.restitution)[0]
    r = scene.particles.radius_m
    h0 = flights[0]["apex_m"] - r
    for k in (1, 2):
        assert flights[k]["apex_m"] - r == pytest.approx(h0 * e ** (2 * k), rel=0.01)
    # the wall is the particle's material: m* = m, R* = R, Y* = E / (2 (1 - nu^2)); same e
    ode = normal_impact_integrals(scene, 0.4, wall=True)
    assert ode["restitution"] == pytest.approx(e, rel=1e-6)


def test_outputs_match_the_liggghts_layout(tmp_path):
    scene = _scene("settling", particles__count=150, time__duration_s=0.01,
                   output__particles_interval_s=0.002)
    solver, run, result = _run(scene, tmp_path)
    steps = [s for s, _ in particle_files(run)]
    assert steps == [0, 1000, 2000, 3000, 4000, 5000]
    assert [s for s, _ in contact_files(run)] == steps
    frame = read_particles(particle_files(run)[-1][1])
    assert frame.count == 150 and np.all(np.diff(frame.id) == 1) and frame.id[0] == 1
    np.testing.assert_allclose(frame.mass_kg, scene.particles.mass_kg)
    assert np.all(frame.position_m[:, 2] == 0) and np.all(frame.velocity_m_s[:, 2] == 0)
    read_contacts(contact_files(run)[-1][1])
    log = (run / "log.reference").read_text().splitlines()
    thermo = [ln for ln in log if ln and ln.split()[0].isdigit()]
    assert thermo[0].split()[:2] == ["0", "150"] and thermo[-1].split()[0] == "5000"
    entries = ET.parse(run / "particles.pvd").getroot().findall("./Collection/DataSet")
    assert len(entries) == 6
    assert result.particle_count_start == result.particle_count_end == 150
    assert (run / "reference.json").is_file()


def test_sphere_inertia_in_2d():
    scene = load_scene(CASES / "binary-collision/hooke.toml")
    eng = ReferenceEngine(scene)
    p = scene.particles
    assert eng.inertia == pytest.approx(p.mass_kg * p.diameter_m**2 / 10, rel=1e-12)
    assert eng.mass == pytest.approx(2650 * math.pi * 0.33e-3**3 / 6, rel=1e-12)


def test_lost_particle_names_step_particle_and_quantity(tmp_path):
    scene = _scene("bounce", time__duration_s=0.01, gravity=None)
    data = scene.model_dump()
    data["particles"]["explicit"][0]["velocity_m_s"] = [0.0, 5.0, 0.0]
    with pytest.raises(SolverFailed) as info:
        _run(Scene.model_validate(data), tmp_path)
    msg = str(info.value)
    assert "particle 1 was lost" in msg and "y = " in msg and "step " in msg
    assert "log.reference" in msg


def test_non_finite_value_is_an_error():
    eng = ReferenceEngine(load_scene(CASES / "binary-collision/scene.toml"))
    eng.v[0, 1] = np.nan
    with pytest.raises(SolverFailed, match="particle 2 has a non-finite"):
        eng.step(5)
        eng.check()


def test_frozen_bed_never_moves():
    scene = _scene("settling", particles__count=300, time__duration_s=0.01)
    data = scene.model_dump()
    data["bed"] = {"frozen_below_m": 0.006}
    scene = Scene.model_validate(data)
    eng = ReferenceEngine(scene)
    frozen = ~eng.mobile
    assert 10 < frozen.sum() < 300
    x0 = eng.positions()[frozen]
    eng.step(2000)
    np.testing.assert_array_equal(eng.positions()[frozen], x0)
    assert np.all(eng.velocities()[frozen] == 0)


def test_external_force_hook():
    scene = _scene("bounce", gravity=None, walls__bottom=False)
    eng = ReferenceEngine(scene)
    F = np.array([[2e-5, -1e-5, 3.0]])  # z is dropped in 2D
    eng.external_force = F
    n = 1000
    v0 = eng.velocities()
    eng.step(n)
    m = scene.particles.mass_kg
    # LIGGGHTS semantics (a force fix acts in post_force): the first half kick after the
    # change still uses the previous force, so the new force acts for n - 1/2 steps
    np.testing.assert_allclose(eng.velocities()[0, :2],
                               v0[0, :2] + F[0, :2] / m * (n - 0.5) * scene.time.dem_dt_s, rtol=1e-9)
    assert eng.velocities()[0, 2] == 0.0
    np.testing.assert_allclose(eng.external_force, [[2e-5, -1e-5, 0.0]])


def test_collision_across_the_periodic_boundary_is_the_same():
    base = load_scene(CASES / "binary-collision/scene.toml")
    data = base.model_dump()
    shifted = Scene.model_validate(data)
    data2 = base.model_dump()
    for p in data2["particles"]["explicit"]:
        p["position_m"] = [(p["position_m"][0] + 0.005) % 0.01, p["position_m"][1], p["position_m"][2]]
    shifted = Scene.model_validate(data2)
    a, b = ReferenceEngine(base), ReferenceEngine(shifted)
    a.step(30000)
    b.step(30000)
    # the contact starts exactly on a step boundary in this scene (1 mm gap at 1 m/s, dt
    # 5e-8 s), so round-off can move it by one step: a 3e-6 change of the restitution
    np.testing.assert_allclose(b.velocities(), a.velocities(), rtol=2e-5, atol=1e-12)
    np.testing.assert_allclose(b.angular_velocities(), a.angular_velocities(), atol=1e-9)


def test_history_survives_neighbour_rebuilds():
    """A forced neighbour rebuild keeps every touching pair's shear and leaves the forces unchanged."""
    scene = _scene("settling", particles__count=200, particles__fill_y_min_m=0.0002,
                   particles__fill_y_max_m=0.003, time__duration_s=0.05)
    eng = ReferenceEngine(scene)
    eng.step(20000)
    assert eng.contact_count > 50
    key0, shear0 = eng.pairs.key.copy(), eng.shear.copy()
    touching0 = eng._pair_touch.copy()
    assert np.count_nonzero(np.linalg.norm(shear0[:, touching0], axis=0)) > 50
    eng._compute_forces(update_history=False)
    f0, t0 = eng.f.copy(), eng.tq.copy()
    eng._rebuild()
    pos = np.searchsorted(eng.pairs.key, key0[touching0])
    np.testing.assert_array_equal(eng.pairs.key[pos], key0[touching0])
    np.testing.assert_array_equal(eng.shear[:, pos], shear0[:, touching0])
    eng._compute_forces(update_history=False)
    np.testing.assert_allclose(eng.f, f0, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(eng.tq, t0, rtol=1e-9, atol=1e-22)
