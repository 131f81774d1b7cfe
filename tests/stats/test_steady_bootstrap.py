"""Steady-state detection, correlation time and block bootstrap on synthetic series."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.stats.bootstrap import bands, make_blocks, replicate_weights
from orchestrator.stats.steady import detect_steady, integrated_correlation_time

SEED_SERIES = Path(__file__).resolve().parent / "data" / "seed-2010-k-epsilon-series.csv"
"""Q(t) and y_cm(t) of the seed case's 6.59 s run with the paper's k-epsilon (its report's series.csv)."""


def ar1(n, phi, rng):
    x = np.zeros(n)
    e = rng.normal(size=n)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def noise(n, phi, sd, rng):
    """AR(1) noise of standard deviation sd: tau_int = dt (1/2 + phi/(1 - phi)), 4.5 dt for phi = 0.8."""
    return sd * math.sqrt(1 - phi**2) * ar1(n, phi, rng)


# Q(t) like the k-epsilon seed run's (data/seed-2010-k-epsilon-series.csv): 0.22 kg/m/s at 2.9 s, up linearly to a plateau
# of 0.62 from 4.5 s to 6.6 s; noise as measured on that plateau (sd 0.013 kg/m/s, tau 0.1 s), 50 Hz.
DT, T_END, T_RISE_END, PLATEAU = 0.02, 6.6, 4.5, 0.62
NOISE_SD, PHI = 0.013, 0.8
EARLY_TOLERANCE_S = 0.35
"""How early the detector may place the end of the rise. The rise gains 0.25 kg/m/s per second: its last
0.2-0.3 s stay within two standard errors of a ~0.5 s mean of this noise (sd 0.013, tau 0.09 s), so no test
can tell them from the plateau; what they leave in the window shifts its mean by less than 2 of its
standard errors."""


def seed_like_rise(seed):
    t = np.arange(int(round(T_END / DT)) + 1) * DT
    clean = np.interp(t, [0.0, 2.9, T_RISE_END, T_END], [0.0, 0.22, PLATEAU, PLATEAU])
    return t, clean, clean + noise(t.size, PHI, NOISE_SD, np.random.default_rng(seed))


@pytest.mark.parametrize("seed", range(10))
def test_a_rise_until_4_5_s_is_steady_only_from_about_4_5_s(seed):
    """The old detector called these steady from 3.1-3.3 s (its band took its width from the rise itself)."""
    t, clean, x = seed_like_rise(seed)
    st = detect_steady(t, x, "Q")
    assert st.reached, st.reason
    assert T_RISE_END - EARLY_TOLERANCE_S <= st.time_s <= T_RISE_END + 0.5, st.reason
    # what the rise left in the window shifts its mean by less than 2 standard errors of that mean
    w = t >= st.time_s
    bias = clean[w].mean() - PLATEAU
    se_mean = NOISE_SD * math.sqrt((1 + PHI) / (1 - PHI) / w.sum())  # the noise's exact 2 tau/dt = 9
    assert abs(bias) < 2 * se_mean
    d = st.as_dict()
    assert d["reached"] and d["time_s"] == st.time_s and abs(d["change_over_window"]) <= d["change_limit"]


@pytest.mark.parametrize("phi", [0.0, 0.8])
def test_a_flat_noisy_series_is_steady_early(phi):
    t = np.arange(351) * DT
    times = []
    for seed in range(10):
        st = detect_steady(t, PLATEAU + noise(t.size, phi, 0.03, np.random.default_rng(100 + seed)))
        assert st.reached, st.reason
        times.append(st.time_s)
    # two tests at 2 sigma reject a flat start now and then: the start moves on a little, never far
    assert sum(ts <= 0.5 for ts in times) >= 8 and max(times) < 0.5 * t[-1], times


@pytest.mark.parametrize("shape", ["linear", "saturating"])
def test_a_series_rising_to_the_end_is_not_steady(shape):
    t = np.arange(351) * DT
    clean = 0.2 + 0.4 * t / t[-1] if shape == "linear" else 0.6 * (1 - np.exp(-t / 3.0))
    for seed in range(5):
        x = clean + noise(t.size, PHI, 0.015 if shape == "linear" else 0.005, np.random.default_rng(200 + seed))
        st = detect_steady(t, x)
        assert not st.reached and math.isnan(st.time_s), st.reason
        assert st.reason.startswith("still drifting")


def test_a_constant_signal_is_steady_from_the_start():
    t = np.arange(50) * 0.01
    for value in (0.0, 0.3, 3.5e-3):
        st = detect_steady(t, np.full(t.size, value))
        assert st.reached and st.time_s == 0.0


def test_too_short_a_series_cannot_be_steady():
    st = detect_steady(np.arange(3) * 0.1, np.ones(3))
    assert not st.reached and "too few" in st.reason


def test_the_seed_run_is_no_longer_steady_half_way_up_its_rise():
    """The measured defect: Q(t) of the seed run rose until about 4.5 s; the old detector said steady from 3.26 s.

    The plateau itself wanders (0.63 at 5.3 s, 0.58 at 6.5 s), so the rise's last few tenths of a second
    cannot be told from it; 3.9 s is where Q is within 15 % of the plateau.
    """
    t, q, ycm = np.loadtxt(SEED_SERIES, delimiter=",", skiprows=1, unpack=True)
    st = detect_steady(t, q, "Q")
    assert st.reached and 3.9 <= st.time_s <= 4.6, st.reason
    assert detect_steady(t, ycm, "y_cm").reached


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
    assert not st.reached and math.isnan(st.time_s)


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


def test_the_report_of_a_run_still_speeding_up_says_so(tmp_path):
    """Q(t) grows to the end of the run: no steady state, the window is the last half and the page says why."""
    from orchestrator.report.cli import build_report

    from .synth import frame, lattice_bed, scene_dict, write_run

    bed = lattice_bed(0.02, 0.002)
    frames = [frame(1000 * s, bed, np.column_stack([np.full(len(bed), 0.01 * s), np.zeros((len(bed), 2))]))
              for s in range(41)]
    write_run(tmp_path / "run", scene_dict(0.02, 0.05, duration=0.4, interval=0.01), frames)
    rep = build_report(tmp_path / "run", out=tmp_path / "report", replicates=50)
    res = rep["result"]
    assert not res.steady.reached and math.isnan(res.steady.time_s)
    assert not res.steady.Q.reached and res.steady.y_cm.reached  # the bed itself does not move
    assert res.window.t0_s == pytest.approx(0.2) and res.window.t1_s == pytest.approx(0.4)
    assert res.window.source.startswith("last half of the run (steady state not detected: Q: still drifting")
    assert "still drifting" in (tmp_path / "report" / "report.html").read_text()
    assert (tmp_path / "report" / "series.png").stat().st_size > 10_000
