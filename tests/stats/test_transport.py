"""A known flux profile q0 exp(-h/lambda): the fit recovers q0 and lambda within its bootstrap band."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.stats import Options, analyse, load_run, sample_run
from orchestrator.stats.pipeline import grid_for
from orchestrator.stats.transport import fit_exponential

from .synth import D, MASS, write_saltation_run

L, H = 0.02, 0.1
BED_TOP = 0.002
LAM = 0.008  # decay length of the saltation layer
U = 3.0  # streamwise speed of every saltating particle
NSALT = 2500
SNAPS = 30


@pytest.fixture(scope="module")
def flux_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("flux")
    y_b = write_saltation_run(d, 7, L, H, BED_TOP, LAM, U, NSALT, SNAPS)
    run = load_run(d)
    opts = Options(bins=100, replicates=400)
    sample_run(run, d / "stats.h5", grid_for(run, opts))
    return y_b, analyse(d / "stats.h5", run, (0.0, 1.0), opts)


def test_fit_recovers_q0_and_lambda(flux_run):
    y_b, res = flux_run
    fit = res.fit
    assert fit.ok and fit.bins_used >= 20
    y_s = res.surface.height_m
    # truth at the detected surface: q(h) = N m U / (L depth lambda) exp(-(h + y_s - y_b)/lambda)
    q0_true = NSALT * MASS * U / (L * D * LAM) * np.exp(-(y_s - y_b) / LAM)
    lam = fit.lambda_m
    q0 = fit.q0
    assert lam.p2_5 <= LAM <= lam.p97_5, lam
    assert q0.p2_5 <= q0_true <= q0.p97_5, (q0, q0_true)
    assert abs(lam.value / LAM - 1) < 0.05
    assert abs(q0.value / q0_true - 1) < 0.1
    assert fit.note is None  # the transport is significant


def test_total_Q_is_the_column_flux(flux_run):
    _, res = flux_run
    # every saltating particle below H carries m U; Q = sum m u / (L depth)
    expected = NSALT * (1 - np.exp(-(H - 0.0025) / LAM)) * MASS * U / (L * D)
    assert abs(res.Q_mean.value / expected - 1) < 0.02
    # and Q equals the integral of the 100-bin q profile
    b = res.binnings["bins100"]
    integral = np.sum(b.profiles.q.value * (b.upper_m - b.lower_m))
    np.testing.assert_allclose(integral, res.Q_mean.value, rtol=1e-9)


def test_fit_function_exact_on_noise_free_data():
    h = np.linspace(0.001, 0.05, 40)
    q = 2.5 * np.exp(-h / 0.01)
    f = fit_exponential(h, q, np.ones_like(h), np.ones_like(h, dtype=bool))
    assert abs(f.q0 - 2.5) < 1e-9 and abs(f.lam_m - 0.01) < 1e-12
    bad = fit_exponential(h[:2], q[:2], np.ones(2), np.ones(2, dtype=bool))
    assert not bad.ok
