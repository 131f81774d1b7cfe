"""Steady-state detection and the correlation time of a time series.

Steady state (applied to Q(t) and to the particles' centre-of-mass height y_cm(t); the run is
steady from the later of the two times): a series is steady from the earliest time t_s after
which what is left of it, the window [t_s, end], shows no significant trend.

1. noise: a mean over m samples of the noise has the variance sd^2 (2 tau / dt) / m, sd the
   standard deviation and tau the integrated correlation time (the series counts m dt / (2 tau)
   independent samples: the bootstrap's block averaging, blocks of 2 tau, in closed form). Both
   are measured about a straight-line fit (so that a drift does not pass for noise) on the last
   third of the series, the part most likely steady, and on the rest of each window tested
   (all but its first 20 %), which is longer when the series is steady early; the larger of the
   two is used (a short stretch underestimates the variance of correlated noise);
2. candidate starts t_s: every sample (at most MAX_CANDIDATES of them, evenly spaced) that
   leaves a window of at least MIN_FRACTION of the run and MIN_CORRELATION_TIMES tau;
3. two tests of the window, each two-sided at Z standard errors (Z = 2: about 95 %):
   - trend: the least-squares slope b over the window, se(b) = sd sqrt((2 tau/dt) / Sxx);
   - start against the rest (after Geweke 1992): the mean of the window's first START_FRACTION
     against the mean of the rest, se = sd sqrt((2 tau/dt) (1/k1 + 1/k2)). A line fitted over
     a long window dilutes a transient that fills only the window's start (a rise that ends
     just after t_s, then a long plateau); this test does not;
   a change (b x window length, or the difference) of at most FLOOR_FRACTION of the whole
   series' range (plus rounding) is no trend (a signal that has become constant has sd = 0);
4. t_s is the start of the earliest window that passes both. If none does, the series still
   drifts at the end of the run: ``reached = False``, ``time_s`` NaN (the pipeline's window then
   falls back to the last half of the run).

What "no significant trend" bounds: ``change_limit`` = Z se(b x window length), the smallest
change over the window the trend test would have seen; a transient smaller than the noise
(e.g. the last few tenths of a second of a rise) can end after t_s. The old detector (a band of
+- 3 sd of the moving average about the last half's mean) put the band's width from the drift
itself and called a series steady half-way up a rise that lasted into its reference half.

Correlation time: tau_int = dt (1/2 + sum_k rho_k), summing the normalised
autocorrelation rho_k until it first drops below zero (initial positive sequence).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Z = 2.0
"""each test is two-sided at Z standard errors (about 95 %)"""
TAIL_FRACTION = 1 / 3
"""the noise (sd, tau) is measured on this last fraction of the series, about its straight line"""
MIN_FRACTION = 0.25
MIN_CORRELATION_TIMES = 10.0
"""a steady window holds at least this fraction of the run's samples and this many tau"""
START_FRACTION = 0.2
"""the start-against-the-rest test: the window's first 20 % against its last 80 %"""
FLOOR_FRACTION = 1e-3
"""changes of at most this fraction of the whole series' range are no trend, significant or not"""
MIN_SAMPLES = 8
"""fewer samples (in the series, or in a window) cannot show a trend or its absence"""
MAX_CANDIDATES = 500
"""candidate starts: every sample, or evenly spaced ones when the series is longer"""


def integrated_correlation_time(x: np.ndarray, dt: float) -> float:
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 3:
        return 0.5 * dt
    y = x - x.mean()
    var = float(np.dot(y, y)) / n
    scale = float(np.max(np.abs(x))) if n else 0.0
    if var <= (1e-14 * scale) ** 2 or var == 0.0:
        return 0.5 * dt
    f = np.fft.rfft(y, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / (var * np.arange(n, 0, -1))
    head = acf[1:n // 2]
    negative = np.flatnonzero(head < 0)
    total = 0.5 + float(head[:negative[0]].sum() if negative.size else head.sum())
    return float(total * dt)


@dataclass(frozen=True)
class WindowTest:
    """The two trend tests of one window [start_s, end]."""

    start_s: float
    samples: int
    mean: float
    slope_per_s: float
    slope_se_per_s: float
    duration_s: float
    start_minus_rest: float
    start_minus_rest_se: float
    floor: float
    """changes of at most this much are no trend, significant or not"""

    @property
    def change(self) -> float:
        """slope x window length: how much the fitted line rises over the window"""
        return self.slope_per_s * self.duration_s

    @property
    def change_limit(self) -> float:
        """the smallest change over the window the trend test detects (Z standard errors, or the floor)"""
        return max(Z * self.slope_se_per_s * self.duration_s, self.floor)

    @property
    def trend(self) -> bool:
        return abs(self.slope_per_s) > Z * self.slope_se_per_s and abs(self.change) > self.floor

    @property
    def start_differs(self) -> bool:
        d = self.start_minus_rest
        return abs(d) > Z * self.start_minus_rest_se and abs(d) > self.floor

    @property
    def passes(self) -> bool:
        return not (self.trend or self.start_differs)


@dataclass(frozen=True)
class SteadyState:
    signal: str
    time_s: float
    """start of the steady window; NaN when not reached"""
    reached: bool
    reason: str
    correlation_time_s: float
    noise_sd: float
    test: WindowTest | None = None
    """the tests of the steady window (reached) or of the last, shortest window tried (not reached)"""

    def as_dict(self) -> dict:
        w = self.test
        nan = float("nan")
        return {
            "signal": self.signal,
            "time_s": self.time_s,
            "reached": self.reached,
            "reason": self.reason,
            "correlation_time_s": self.correlation_time_s,
            "noise_sd": self.noise_sd,
            "window_start_s": w.start_s if w else nan,
            "window_samples": w.samples if w else 0,
            "window_mean": w.mean if w else nan,
            "slope_per_s": w.slope_per_s if w else nan,
            "slope_se_per_s": w.slope_se_per_s if w else nan,
            "change_over_window": w.change if w else nan,
            "change_limit": w.change_limit if w else nan,
            "start_minus_rest": w.start_minus_rest if w else nan,
            "start_minus_rest_se": w.start_minus_rest_se if w else nan,
            "method": METHOD,
        }


METHOD = (f"earliest start after which neither the least-squares slope of the rest of the series nor the"
          f" difference of its first {START_FRACTION:.0%} and the remainder exceeds {Z:g} standard errors"
          f" (noise sd and correlation time about the straight line of the last third or of the window's"
          f" remainder, the larger); windows at least {MIN_FRACTION:.0%} of the run and"
          f" {MIN_CORRELATION_TIMES:g} correlation times")


def _long_run_variance(t: np.ndarray, x: np.ndarray, dt: float) -> tuple[float, float, float]:
    """(sd, tau, sd^2 2 tau/dt) of x about its straight line: m times the variance of a mean of m samples."""
    r = x - np.polyval(np.polyfit(t, x, 1), t) if x.size > 2 else x - x.mean()
    sd = float(r.std(ddof=2)) if r.size > 2 else 0.0
    tau = integrated_correlation_time(r, dt)
    return sd, tau, sd**2 * max(2.0 * tau / dt, 1.0)


def _start_count(m: int) -> int:
    return min(max(1, int(round(START_FRACTION * m))), m - 1)


def _test_window(tw: np.ndarray, xw: np.ndarray, lrv: float, floor: float) -> WindowTest:
    """Both tests of one window; ``lrv``: the long-run variance sd^2 (2 tau/dt) of its noise."""
    m = xw.size
    tc = tw - tw.mean()
    sxx = float(tc @ tc)
    mean = float(xw.mean())
    slope = float(tc @ (xw - mean)) / sxx if sxx > 0 else 0.0
    se = math.sqrt(lrv / sxx) if sxx > 0 else math.inf
    k1 = _start_count(m)
    diff = float(xw[:k1].mean() - xw[k1:].mean())
    dse = math.sqrt(lrv * (1.0 / k1 + 1.0 / (m - k1)))
    return WindowTest(float(tw[0]), m, mean, slope, se, float(tw[-1] - tw[0]), diff, dse, floor)


def detect_steady(t: np.ndarray, x: np.ndarray, signal: str = "Q") -> SteadyState:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < MIN_SAMPLES:
        return SteadyState(signal, math.nan, False, f"{n} samples: too few to tell", math.nan, math.nan)
    dt = float(np.median(np.diff(t)))
    k = max(3, int(math.ceil(TAIL_FRACTION * n)))
    sd, tau, lrv_tail = _long_run_variance(t[n - k:], x[n - k:], dt)
    floor = FLOOR_FRACTION * float(x.max() - x.min()) + 1e-12 * float(np.abs(x).max()) + 1e-300
    min_len = max(int(math.ceil(MIN_CORRELATION_TIMES * tau / dt)), int(math.ceil(MIN_FRACTION * n)), MIN_SAMPLES)
    last_start = n - min_len
    if last_start < 0:
        return SteadyState(signal, math.nan, False,
                           f"{n} samples: fewer than the {min_len} a steady window needs"
                           f" ({MIN_CORRELATION_TIMES:g} correlation times of {tau:.3g} s)", tau, sd)
    starts = np.arange(0, last_start + 1, max(1, int(math.ceil((last_start + 1) / MAX_CANDIDATES))))
    for i in starts:
        j = i + _start_count(n - i)  # the rest of the window: its noise where the series is steady early
        sd_r, tau_r, lrv_rest = _long_run_variance(t[j:], x[j:], dt)
        w = _test_window(t[i:], x[i:], max(lrv_tail, lrv_rest), floor)
        if w.passes:
            if lrv_rest > lrv_tail:
                sd, tau = sd_r, tau_r
            return SteadyState(signal, float(t[i]), True,
                               f"no significant trend from {t[i]:.4g} to {t[-1]:.4g} s (change {w.change:.3g},"
                               f" detectable {w.change_limit:.3g})", tau, sd, w)
    what = "trend" if w.trend else "difference between the start and the rest"
    return SteadyState(signal, math.nan, False,
                       f"still drifting: a significant {what} down to the shortest window, the last"
                       f" {t[-1] - w.start_s:.4g} s (change {w.change:.3g}, start - rest {w.start_minus_rest:.3g})",
                       tau, sd, w)
