"""The log-law fit recovers u*, z0 and the origin of a closed-form profile, with the closure's kappa."""

import numpy as np
import pytest

from orchestrator.gas.closure import KAPPA as MIXING_LENGTH_KAPPA
from orchestrator.gas.closure import log_law_kappa
from orchestrator.inputs.mesh import graded_edges
from orchestrator.stats.loglaw import fit_log_law, fit_log_law_many
from orchestrator.stats.pipeline import log_law_kappa_for

KAPPA_KE = log_law_kappa("k-epsilon")  # sqrt((C2 - C1) sigmaEps sqrt(Cmu)) of the standard constants


def profile(u_star, z0, depth, kappa):
    edges = graded_edges(0.35, 70, 10.0)
    yc = 0.5 * (edges[1:] + edges[:-1])
    surface = 7.9e-3
    return yc, surface, u_star / kappa * np.log(np.maximum(yc - (surface - depth), 1e-12) / z0)


def test_the_k_epsilon_kappa_is_0433():
    assert KAPPA_KE == pytest.approx(0.4327, abs=1e-4)
    assert log_law_kappa("k-epsilon-two-phase") == KAPPA_KE
    assert MIXING_LENGTH_KAPPA == 0.41


@pytest.mark.parametrize("u_star, z0, depth", [(3.5, 1.1e-5, 0.0), (3.5, 12.6e-3, 16.5e-3), (0.6, 1e-4, 2e-3)])
def test_recovers_a_k_epsilon_log_profile_with_its_kappa(u_star, z0, depth):
    """A profile with the k-epsilon constants' slope u*/0.433 gives back u* with kappa 0.433, ~5 % low with 0.41."""
    yc, surface, u = profile(u_star, z0, depth, KAPPA_KE)
    fit = fit_log_law(yc, u, surface, 1e-3, 0.15, max_depth_m=0.05, kappa=KAPPA_KE)
    assert fit.ok and fit.rows > 10 and fit.kappa == KAPPA_KE
    assert fit.u_star_m_s == pytest.approx(u_star, rel=2e-3)
    assert fit.origin_depth_m == pytest.approx(depth, abs=5e-5)  # the scan step is 25 um
    assert fit.z0_m == pytest.approx(z0, rel=0.02, abs=2e-6)
    assert fit.rms_m_s < 0.01 * u_star
    # the old constant 0.41 on the same profile: u* low by 0.41/0.433 - 1 = -5.2 %, z0 and origin unchanged
    old = fit_log_law(yc, u, surface, 1e-3, 0.15, max_depth_m=0.05, kappa=0.41)
    assert old.u_star_m_s / u_star - 1 == pytest.approx(0.41 / KAPPA_KE - 1, abs=2e-3)
    assert old.u_star_m_s < 0.96 * u_star
    assert old.z0_m == fit.z0_m and old.origin_depth_m == fit.origin_depth_m


def test_recovers_a_mixing_length_profile_with_0_41():
    yc, surface, u = profile(3.5, 1.1e-5, 0.0, MIXING_LENGTH_KAPPA)
    fit = fit_log_law(yc, u, surface, 1e-3, 0.15, max_depth_m=0.05, kappa=log_law_kappa("mixing-length"))
    assert fit.u_star_m_s == pytest.approx(3.5, rel=2e-3)


def test_replicates_use_the_same_kappa():
    yc, surface, u = profile(3.5, 1e-4, 2e-3, KAPPA_KE)
    (us, _, _, _), _, _ = fit_log_law_many(yc, np.vstack([u, 1.1 * u]), surface, 1e-3, 0.15, 0.05, kappa=KAPPA_KE)
    np.testing.assert_allclose(us, [3.5, 3.85], rtol=2e-3)
    with pytest.raises(ValueError):
        fit_log_law_many(yc, u[None, :], surface, 1e-3, 0.15, 0.05, kappa=0.0)


def test_the_pipeline_takes_kappa_from_the_closure():
    for closure in ("k-epsilon", "k-epsilon-two-phase", "mixing-length"):
        kappa, source = log_law_kappa_for(closure)
        assert kappa == log_law_kappa(closure) and repr(closure) in source and "fallback" not in source
    kappa, source = log_law_kappa_for("laminar")
    assert kappa == 0.41 and "'laminar'" in source and "no log layer" in source and "fallback" in source


def test_no_fit_without_rows_or_shear():
    yc = np.linspace(0.001, 0.1, 20)
    assert not fit_log_law(yc, np.ones(20), 0.099, 1e-3, 0.2, 0.05, kappa=KAPPA_KE).ok  # fewer than 3 rows
    assert not fit_log_law(yc, -np.log(yc), 0.0, 1e-3, 0.2, 0.05, kappa=KAPPA_KE).ok  # velocity falls with height
