"""Cross-checks against the real LIGGGHTS: same scene, same start, same laws and integrator.

A missing LIGGGHTS fails these tests (``liggghts_binary`` fixture), it never skips them.
"""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.validation.compare import compare, run_solver
from orchestrator.output.particles import iter_particles
from orchestrator.scene import load_scene
from orchestrator.scene.model import Scene

from ...conftest import CASES

pytestmark = pytest.mark.solver


def _both(scene: Scene, tmp_path, **ref_kw):
    run_solver("liggghts", scene, tmp_path / "liggghts")
    run_solver("reference", scene, tmp_path / "reference", **ref_kw)
    return list(iter_particles(tmp_path / "liggghts")), list(iter_particles(tmp_path / "reference"))


def _assert_same_trajectories(lig, ref, d, pos_tol=1e-6, vel_rtol=1e-8):
    assert [f.step for f in lig] == [f.step for f in ref]
    for a, b in zip(lig, ref):
        assert a.count == b.count
        dx = np.abs(a.position_m - b.position_m)
        np.testing.assert_array_less(dx.max(), pos_tol * d, err_msg=f"positions at step {a.step}")
        vscale = max(np.abs(a.velocity_m_s).max(), 1e-12)
        np.testing.assert_allclose(b.velocity_m_s, a.velocity_m_s, rtol=0, atol=vel_rtol * vscale,
                                   err_msg=f"velocities at step {a.step}")
        wscale = max(np.abs(a.angular_velocity_rad_s).max(), 1e-12)
        np.testing.assert_allclose(b.angular_velocity_rad_s, a.angular_velocity_rad_s, rtol=0,
                                   atol=vel_rtol * wscale, err_msg=f"spins at step {a.step}")


@pytest.mark.parametrize("case", ["binary-collision/scene.toml", "binary-collision/hooke.toml",
                                  "binary-collision/oblique.toml"])
def test_collisions_agree_step_by_step(liggghts_binary, case, tmp_path):
    scene = load_scene(CASES / case)
    lig, ref = _both(scene, tmp_path)
    _assert_same_trajectories(lig, ref, scene.particles.diameter_m)


def test_compare_oblique_passes(liggghts_binary, tmp_path):
    report = compare(CASES / "binary-collision/oblique.toml", tmp_path)
    assert report.passed, [(r.quantity, r.difference, r.tolerance) for r in report.rows if not r.passed]
    names = [r.quantity for r in report.rows]
    assert "restitution" in names and "contact time" in names and any("rebound spin" in n for n in names)


def _short_bounce(duration=0.06) -> Scene:
    data = load_scene(CASES / "bounce").model_dump()
    data["time"]["duration_s"] = duration
    return Scene.model_validate(data)


def test_bounce_trajectory_agrees_exactly(liggghts_binary, tmp_path):
    """Both use the sphere's inertia in 2D (the deck is one sphere layer in a 3D box): the whole
    bounce, spin included, agrees to round-off."""
    scene = _short_bounce()
    lig, ref = _both(scene, tmp_path)
    _assert_same_trajectories(lig, ref, scene.particles.diameter_m)


def test_bounce_vertical_motion_agrees_with_sphere_inertia(liggghts_binary, tmp_path):
    scene = _short_bounce()
    lig, ref = _both(scene, tmp_path)
    for a, b in zip(lig, ref):
        assert abs(a.position_m[0, 1] - b.position_m[0, 1]) < 1e-6 * scene.particles.diameter_m
        assert b.velocity_m_s[0, 1] == pytest.approx(a.velocity_m_s[0, 1], rel=1e-8, abs=1e-12)


def test_bounce_spin_agrees_with_sphere_inertia(liggghts_binary, tmp_path):
    scene = _short_bounce()
    lig, ref = _both(scene, tmp_path)
    assert ref[-1].velocity_m_s[0, 0] == pytest.approx(lig[-1].velocity_m_s[0, 0], rel=1e-6)


def test_small_settling_agrees_then_matches_statistically(liggghts_binary, tmp_path):
    data = load_scene(CASES / "settling").model_dump()
    data["particles"].update(count=300, fill_y_min_m=0.0003, fill_y_max_m=0.004)
    data["time"]["duration_s"] = 0.04
    data["output"]["particles_interval_s"] = 0.004
    scene = Scene.model_validate(data)
    lig, ref = _both(scene, tmp_path)
    d = scene.particles.diameter_m
    # identical laws, integrator and start: the first snapshots agree to round-off
    _assert_same_trajectories(lig[:3], ref[:3], d, pos_tol=1e-5, vel_rtol=1e-6)
    a, b = lig[-1], ref[-1]
    assert a.count == b.count == 300
    # at the end (chaos has had time to act) the beds still agree in the mean
    assert np.mean(b.position_m[:, 1]) == pytest.approx(np.mean(a.position_m[:, 1]), abs=0.5 * d)
