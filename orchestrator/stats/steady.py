"""Steady-state detection and the correlation time of a time series.

Steady state (applied to Q(t) and to the particles' centre-of-mass height
y_cm(t); the run is steady from the later of the two times):

1. reference: the last half of the series; its mean m and, of the moving
   average over w samples (w = max(3, 2 tau / dt) from the autocorrelation of
   the last half), the standard deviation s;
2. fluctuation band: m +/- (3 s + 1e-3 * (max - min of the whole series)); the
   second term keeps the band open for a signal that has become constant;
3. t_ss: the start time of the earliest moving-average window after which
   every moving average stays inside the band.

If t_ss falls inside the reference half, or the reference half itself drifts
(the means of its two halves differ by more than 3 standard errors, the
standard error from the scatter about the half's linear trend, widened by its
correlation time: sd * sqrt(2 tau / (dt n))),
the series was still drifting when the run ended and the result says so
(``reached = False``); the window then falls back to the last half of the run.

Correlation time: tau_int = dt (1/2 + sum_k rho_k), summing the normalised
autocorrelation rho_k until it first drops below zero (initial positive sequence).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    total = 0.5
    for k in range(1, n // 2):
        if acf[k] < 0:
            break
        total += acf[k]
    return float(total * dt)


@dataclass(frozen=True)
class SteadyState:
    signal: str
    time_s: float
    reached: bool
    band: tuple[float, float]
    reference_mean: float
    moving_window: int
    correlation_time_s: float

    def as_dict(self) -> dict:
        return {
            "signal": self.signal,
            "time_s": self.time_s,
            "reached": self.reached,
            "band_low": self.band[0],
            "band_high": self.band[1],
            "reference_mean": self.reference_mean,
            "moving_window_samples": self.moving_window,
            "correlation_time_s": self.correlation_time_s,
        }


def detect_steady(t: np.ndarray, x: np.ndarray, signal: str = "Q") -> SteadyState:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n = x.size
    if n < 4:
        return SteadyState(signal, float(t[0]) if n else 0.0, False, (np.nan, np.nan), np.nan, 1, np.nan)
    dt = float(np.median(np.diff(t)))
    half = n // 2
    ref = x[half:]
    tau = integrated_correlation_time(ref, dt)
    w = int(min(max(3, int(np.ceil(2.0 * tau / dt))), max(1, ref.size // 2)))
    kernel = np.ones(w) / w
    ma = np.convolve(x, kernel, mode="valid")  # ma[i] = mean of x[i:i+w]
    ma_ref = ma[half:] if ma.size > half else ma[-1:]
    m = float(ref.mean())
    s = float(ma_ref.std(ddof=1)) if ma_ref.size > 1 else 0.0
    tol = 3.0 * s + 1e-3 * float(x.max() - x.min()) + 1e-300
    lo, hi = m - tol, m + tol
    outside = np.nonzero((ma < lo) | (ma > hi))[0]
    first = int(outside.max()) + 1 if outside.size else 0
    first = min(first, n - 1)
    q = ref.size // 2
    a, b = ref[:q], ref[q:]
    # noise level and correlation of the reference half about its linear trend (a drift must not widen them)
    tr = t[half:]
    resid = ref - np.polyval(np.polyfit(tr, ref, 1), tr) if ref.size > 2 else ref - ref.mean()
    sd = float(resid.std(ddof=1)) if ref.size > 1 else 0.0
    tau_r = integrated_correlation_time(resid, dt)
    se = sd * np.sqrt(max(2.0 * tau_r / dt, 1.0) * (1.0 / max(a.size, 1) + 1.0 / max(b.size, 1)))
    drifting = abs(float(a.mean() - b.mean())) > 3.0 * se + 1e-3 * float(x.max() - x.min()) if q > 0 else False
    return SteadyState(signal, float(t[first]), (first < half) and not drifting, (lo, hi), m, w, tau)
