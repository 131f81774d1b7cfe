"""Velocity statistics per bin from summed moments (paper eq. 14, 18; Figs. 4, 5).

With N samples in a bin over the window (one particle at one output time is a
sample), the mean velocities are u_bar = S_u / N, v_bar = S_v / N and the
fluctuations u' = u_p - u_bar, v' = v_p - v_bar are taken about the window mean
of the bin, so

    <u'v'> = S_uv / N - u_bar v_bar,   <u'^2> = S_uu / N - u_bar^2,   <v'^2> likewise
    C = <u'v'> / sqrt(<u'^2> <v'^2>)

Arrays carry the moments on their last axis (orchestrator.stats.sampling.MOMENTS)
and may have leading axes (bootstrap replicates). Empty bins give NaN; C is NaN
where either variance vanishes.
"""

from __future__ import annotations

import numpy as np

from .sampling import K


def _div(a, b):
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(b > 0, a / np.where(b > 0, b, 1.0), np.nan)


def mean_velocity(sums: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = sums[..., K["n"]]
    return _div(sums[..., K["u"]], n), _div(sums[..., K["v"]], n)


def fluctuation_moments(sums: np.ndarray) -> dict[str, np.ndarray]:
    """<u'^2>, <v'^2>, <u'v'> (population moments over the bin's samples)."""
    n = sums[..., K["n"]]
    ub, vb = mean_velocity(sums)
    uu = _div(sums[..., K["uu"]], n) - ub * ub
    vv = _div(sums[..., K["vv"]], n) - vb * vb
    uv = _div(sums[..., K["uv"]], n) - ub * vb
    return {"uu": np.maximum(uu, 0.0), "vv": np.maximum(vv, 0.0), "uv": uv}


def correlation_coefficient(sums: np.ndarray) -> np.ndarray:
    f = fluctuation_moments(sums)
    den = np.sqrt(f["uu"] * f["vv"])
    scale = np.maximum(_div(sums[..., K["uu"]] + sums[..., K["vv"]], sums[..., K["n"]]), 0.0)
    tiny = den <= 1e-12 * np.where(np.isfinite(scale), scale, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = f["uv"] / den
    return np.where(tiny | ~np.isfinite(den), np.nan, c)


def number_density(sums: np.ndarray, snapshots, bin_volume_m3: np.ndarray) -> np.ndarray:
    """Samples per snapshot per bin volume (1/m3)."""
    return _div(sums[..., K["n"]], np.asarray(snapshots, dtype=float)[..., None]) / bin_volume_m3


def solid_fraction(sums: np.ndarray, snapshots, bin_volume_m3: np.ndarray) -> np.ndarray:
    """Particle volume per snapshot per bin volume (concentration)."""
    return _div(sums[..., K["vol"]], np.asarray(snapshots, dtype=float)[..., None]) / bin_volume_m3
