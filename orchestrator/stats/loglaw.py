"""The wind profile above the bed as a log law: what friction velocity and roughness it shows.

    U(y) = (u*_fit / kappa) ln((y - y_0) / z0)

fitted to the window-mean gas velocity of the cell rows between ``surface + lower`` and
``upper``: ``y_0`` (the virtual origin, reported as its depth below the bed surface) by a
scan, ``u*_fit`` and ``z0`` by least squares at each ``y_0``. Over a bed at rest under a
constant stress, ``u*_fit`` should be the imposed u* and ``z0`` about d/30 (a grain-rough
surface, Nikuradse); a z0 many grains large says the gas model puts the bed's roughness
(and so the wind's origin) far below the grains, which starves the top grains of wind.

``kappa`` is a parameter, not a constant: the slope of the fitted line is u*/kappa, so u*_fit
is only the imposed u* when kappa is the von Karman constant of the log layer the gas closure
in force produces (orchestrator.gas.closure.log_law_kappa: 0.433 for the standard k-epsilon
constants, 0.41 for the mixing length). z0 and the origin do not depend on kappa.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

ORIGIN_SCAN = 2000


@dataclass(frozen=True)
class LogLawFit:
    u_star_m_s: float
    z0_m: float
    origin_depth_m: float
    """depth of the virtual origin y_0 below the bed surface"""
    rms_m_s: float
    rows: int
    y_min_m: float
    y_max_m: float
    kappa: float
    """the von Karman constant u*_fit was computed with"""

    @property
    def ok(self) -> bool:
        return bool(np.isfinite(self.z0_m))


def fit_log_law(y_centres: np.ndarray, u_rows: np.ndarray, surface_m: float, lower_m: float, upper_m: float,
                max_depth_m: float, *, kappa: float) -> LogLawFit:
    """Fit rows with surface + lower < y < upper; the origin is scanned from the surface down to max_depth.

    ``kappa``: the von Karman constant that turns the fitted slope u*/kappa into u*.
    """
    u = np.asarray(u_rows, dtype=float)[None, :]
    (u_star, z0, depth, rms), rows, y_lo = fit_log_law_many(y_centres, u, surface_m, lower_m, upper_m, max_depth_m,
                                                            kappa=kappa)
    return LogLawFit(float(u_star[0]), float(z0[0]), float(depth[0]), float(rms[0]), rows, y_lo, float(upper_m),
                     float(kappa))


def fit_log_law_many(y_centres: np.ndarray, u_rows: np.ndarray, surface_m: float, lower_m: float, upper_m: float,
                     max_depth_m: float, *, kappa: float):
    """The fit of every row of ``u_rows`` (R, ny) at once (bootstrap replicates).

    Returns ((u*, z0, origin depth, rms) as (R,) arrays, rows used, lower height); NaN where
    there are fewer than 3 rows or the velocity does not grow with height.
    """
    kappa = float(kappa)
    if not (np.isfinite(kappa) and kappa > 0):
        raise ValueError(f"kappa must be a positive number, not {kappa!r}")
    y = np.asarray(y_centres, dtype=float)
    u = np.asarray(u_rows, dtype=float)
    y_lo = float(surface_m + lower_m)
    sel = (y > y_lo) & (y < upper_m) & np.all(np.isfinite(u), axis=0)
    n_rows, n = u.shape[0], int(sel.sum())
    nan = np.full(n_rows, np.nan)
    if n < 3:
        return (nan, nan, nan, nan), n, y_lo
    ys, us = y[sel], u[:, sel]
    best_res = np.full(n_rows, np.inf)
    best = [nan.copy(), nan.copy(), nan.copy()]
    for depth in np.linspace(0.0, max_depth_m, ORIGIN_SCAN):
        x = np.log(ys - (surface_m - depth))
        xm = x - x.mean()
        slope = (us @ xm) / (xm @ xm)
        icpt = us.mean(axis=1) - slope * x.mean()
        res = np.sum((us - slope[:, None] * x[None, :] - icpt[:, None]) ** 2, axis=1)
        better = res < best_res
        best_res = np.where(better, res, best_res)
        for k, v in enumerate((slope, icpt, np.full(n_rows, depth))):
            best[k] = np.where(better, v, best[k])
    slope, icpt, depth = best
    good = slope > 0
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        u_star = np.where(good, kappa * slope, np.nan)
        z0 = np.where(good, np.exp(-icpt / slope), np.nan)
    depth = np.where(good, depth, np.nan)
    rms = np.where(good, np.sqrt(best_res / n), np.nan)
    return (u_star, z0, depth, rms), n, y_lo


@dataclass(frozen=True)
class FixedStarFit:
    """The log law with a known u*: roughness z0 and origin y_0 only."""

    u_star_m_s: float
    z0_m: float
    origin_m: float
    """height of the virtual origin y_0"""
    rms_m_s: float
    rows: int
    kappa: float

    @property
    def ok(self) -> bool:
        return bool(np.isfinite(self.z0_m))


def fit_log_law_known_u_star(y_centres: np.ndarray, u_rows: np.ndarray, lower_m: float, upper_m: float,
                             origin_range_m: tuple[float, float], *, u_star: float, kappa: float) -> FixedStarFit:
    """U = (u*/kappa) ln((y - y_0)/z0) with u* given (over a resting bed: the imposed one, since the
    steady stress is the top stress at every height above the grains); rows lower < y < upper.

    The two-parameter fit is well posed where the free three-parameter one trades the origin
    against z0: for each y_0 of the scanned range, ln z0 = mean(ln(y - y_0) - kappa U/u*), and
    the y_0 with the least squares residual wins.
    """
    y = np.asarray(y_centres, dtype=float)
    u = np.asarray(u_rows, dtype=float)
    lo_origin, hi_origin = origin_range_m
    sel = (y > lower_m) & (y < upper_m) & np.isfinite(u)
    n = int(sel.sum())
    if n < 3 or not (u_star > 0 and kappa > 0) or hi_origin >= y[sel].min():
        return FixedStarFit(u_star, float("nan"), float("nan"), float("nan"), n, kappa)
    ys, r = y[sel], kappa * u[sel] / u_star
    best = (np.inf, np.nan, np.nan)
    for y0 in np.linspace(lo_origin, hi_origin, ORIGIN_SCAN):
        x = np.log(ys - y0) - r
        lz = x.mean()
        res = float(np.sum((x - lz) ** 2))
        if res < best[0]:
            best = (res, y0, lz)
    res, y0, lz = best
    rms = float(np.sqrt(res / n)) * u_star / kappa
    return FixedStarFit(float(u_star), float(np.exp(lz)), float(y0), rms, n, float(kappa))
