"""The QoIs on synthetic data with known answers; the Pareto front; errors against the reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.study.metrics import Estimate, RunMetrics, series_mean
from orchestrator.study.pareto import pareto_front
from orchestrator.study.table import error_of

from ..stats.synth import D, MASS, frame, lattice_bed, scene_dict, write_run, write_saltation_run

L, H = 0.02, 0.1
BED_TOP = 0.002
LAM = 0.008
U = 3.0
NSALT = 2500
SNAPS = 30


@pytest.fixture(scope="module")
def salt_metrics(tmp_path_factory):
    """A resting lattice bed under an exponential saltation layer moving at U."""
    d = tmp_path_factory.mktemp("salt")
    write_saltation_run(d / "run", 11, L, H, BED_TOP, LAM, U, NSALT, SNAPS)
    rm = RunMetrics(d / "run", d, bins=100, replicates=200)
    return rm.at((0.0, 0.3))


def test_lambda_comes_back_from_an_exponential_flux(salt_metrics):
    q, _ = salt_metrics
    lam = q["lambda_m"]
    assert lam.ok and lam.sigma > 0
    assert abs(lam.value - LAM) < max(4 * lam.sigma, 0.05 * LAM)


def test_total_q_and_the_near_bed_velocity(salt_metrics):
    q, res = salt_metrics
    expected = NSALT * (1 - np.exp(-(H - 0.0025) / LAM)) * MASS * U / (L * D)
    assert q["Q_kg_m_s"].value == pytest.approx(expected, rel=0.02)
    assert q["Q_kg_m_s"].value == pytest.approx(res.Q_mean.value)  # no transport.csv: the snapshots' Q
    u = q["u_near_bed_m_s"]
    assert u.ok and 0.5 * U < u.value <= U + 1e-9


def test_quantities_without_data_are_nan_with_a_reason(salt_metrics):
    q, _ = salt_metrics
    air = q["air_stress_bed_pa"]
    assert not air.ok and "no gas" in air.reason
    coll = q["collision_stress_pa"]
    assert not coll.ok and coll.reason


def test_no_grains_above_the_bed_gives_lambda_nan_with_a_reason(tmp_path):
    bed = lattice_bed(L, BED_TOP)
    frames = [frame(1000 * s, bed, np.zeros_like(bed)) for s in range(10)]
    write_run(tmp_path / "run", scene_dict(L, H, duration=0.1), frames)
    q, _ = RunMetrics(tmp_path / "run", tmp_path, replicates=50).at((0.0, 0.09))
    assert not q["lambda_m"].ok and "no saltation layer" in q["lambda_m"].reason
    assert not q["u_near_bed_m_s"].ok and "no grains" in q["u_near_bed_m_s"].reason


def test_series_mean_error_is_widened_by_the_correlation_time():
    rng = np.random.default_rng(3)
    n, phi = 20000, 0.9
    x = np.empty(n)
    x[0] = 0.0
    e = rng.normal(0, 1, n)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    t = np.arange(n) * 1e-3
    est = series_mean(t, 5.0 + x, t[0], t[-1])
    theory = math.sqrt(1 / (1 - phi**2) / n * (1 + phi) / (1 - phi))
    assert est.sigma == pytest.approx(theory, rel=0.3)
    assert abs(est.value - 5.0) < 4 * theory
    white = series_mean(t, 5.0 + e, t[0], t[-1])
    assert white.sigma == pytest.approx(1 / math.sqrt(n), rel=0.1)
    assert not series_mean(t, x, 100.0, 200.0).ok


def test_error_combines_both_uncertainties():
    e = error_of(Estimate(12.0, 3.0), Estimate(10.0, 4.0))
    assert e.value == 2.0 and e.sigma == 5.0
    assert e.rel == pytest.approx(0.2) and e.rel_sigma == pytest.approx(0.5)
    assert math.isnan(error_of(Estimate(math.nan, 1.0), Estimate(10.0, 1.0)).rel)


def test_pareto_front():
    cost = [10.0, 5.0, 2.0, 6.0, 1.0, 3.0, np.nan]
    err = [0.0, 1.0, 3.0, 2.0, 10.0, 3.0, 0.5]
    front = pareto_front(cost, err)
    # (6, 2) is beaten by (5, 1); (3, 3) by (2, 3); the NaN cost is never on the front
    assert front.tolist() == [True, True, True, False, True, False, False]
    assert pareto_front([1.0, 1.0], [-2.0, 2.0]).tolist() == [True, True]  # |error|: a tie
