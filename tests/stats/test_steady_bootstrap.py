"""Steady-state detection, correlation time and block bootstrap on synthetic series."""

from __future__ import annotations

import numpy as np

from orchestrator.stats.bootstrap import bands, make_blocks, replicate_weights
from orchestrator.stats.steady import detect_steady, integrated_correlation_time


def ar1(n, phi, rng):
    x = np.zeros(n)
    e = rng.normal(size=n)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def test_relaxation_then_noise_is_steady_after_the_relaxation():
    rng = np.random.default_rng(3)
    t = np.arange(400) * 0.01
    x = 5.0 * (1 - np.exp(-t / 0.3)) + 0.05 * rng.normal(size=t.size)
    st = detect_steady(t, x)
    assert st.reached
    # 5 exp(-t/0.3) falls below the noise band (~0.05) near t = 0.3 ln(100) = 1.4 s
    assert 0.8 < st.time_s < 2.0


def test_a_drifting_series_is_not_steady():
    t = np.arange(200) * 0.01
    st = detect_steady(t, t**2)
    assert not st.reached


def test_correlation_time_of_ar1():
    rng = np.random.default_rng(4)
    phi = 0.8
    tau = integrated_correlation_time(ar1(20000, phi, rng), 1.0)
    # tau_int = 1/2 + phi/(1-phi) = 4.5 for AR(1); the initial-positive-sequence cut biases it a little low
    assert 3.5 < tau < 5.0
    assert integrated_correlation_time(np.ones(50), 1.0) == 0.5


def test_blocks_are_longer_than_twice_the_correlation_time():
    t = np.arange(100) * 0.01
    b = make_blocks(t, 0.047)
    assert b.length * 0.01 > 2 * 0.047 and b.count == 100 // b.length and not b.warning
    few = make_blocks(t[:6], 0.047)
    assert few.warning and few.count >= 1


def test_block_bootstrap_band_covers_the_mean_of_correlated_data():
    """The 95 % band of the mean of an AR(1) series covers the true mean in most of 40 trials."""
    rng = np.random.default_rng(5)
    hits = 0
    for trial in range(40):
        x = ar1(600, 0.8, rng)
        tau = integrated_correlation_time(x, 1.0)
        b = make_blocks(np.arange(x.size, dtype=float), tau)
        blk = b.block_of(np.arange(x.size, dtype=float))
        sums = np.bincount(blk, weights=x, minlength=b.count)
        cnt = np.bincount(blk, minlength=b.count).astype(float)
        w = replicate_weights(b.count, 400, seed=trial)
        rep = (w @ sums) / (w @ cnt)
        bd = bands(rep[:, None])
        hits += bd["p2_5"][0] <= 0.0 <= bd["p97_5"][0]
    assert hits >= 32  # nominal 38 of 40; naive (iid) bands would cover only about 60 %
