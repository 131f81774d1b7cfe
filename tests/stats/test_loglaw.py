"""The log-law fit recovers u*, z0 and the origin of a closed-form profile."""

import numpy as np
import pytest

from orchestrator.gas.mesh import graded_edges
from orchestrator.stats.loglaw import KAPPA, fit_log_law


@pytest.mark.parametrize("u_star, z0, depth", [(3.5, 1.1e-5, 0.0), (3.5, 12.6e-3, 16.5e-3), (0.6, 1e-4, 2e-3)])
def test_recovers_a_log_profile(u_star, z0, depth):
    edges = graded_edges(0.35, 70, 10.0)
    yc = 0.5 * (edges[1:] + edges[:-1])
    surface = 7.9e-3
    u = u_star / KAPPA * np.log(np.maximum(yc - (surface - depth), 1e-12) / z0)
    fit = fit_log_law(yc, u, surface, 1e-3, 0.15, max_depth_m=0.05)
    assert fit.ok and fit.rows > 10
    assert fit.u_star_m_s == pytest.approx(u_star, rel=2e-3)
    assert fit.origin_depth_m == pytest.approx(depth, abs=5e-5)  # the scan step is 25 um
    assert fit.z0_m == pytest.approx(z0, rel=0.02, abs=2e-6)
    assert fit.rms_m_s < 0.01 * u_star


def test_no_fit_without_rows_or_shear():
    yc = np.linspace(0.001, 0.1, 20)
    assert not fit_log_law(yc, np.ones(20), 0.099, 1e-3, 0.2, 0.05).ok  # fewer than 3 rows
    assert not fit_log_law(yc, -np.log(yc), 0.0, 1e-3, 0.2, 0.05).ok  # velocity falls with height
