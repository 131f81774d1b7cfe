"""The flux law of a sweep: Q = a (u*^2 - u_t^2), fitted to the points where grains move.

Weighted least squares of Q against x = u*^2 (a line Q = a x + b, weights 1/sigma^2), then
u_t = sqrt(-b / a); the uncertainties of a and u_t come from the fit's covariance (scaled by
the reduced chi^2 when it exceeds one: the scatter of the points is then the better measure)
and the delta method.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class FluxFit:
    a_kg_s_m3: float
    a_sigma: float
    u_t_m_s: float
    u_t_sigma: float
    points: int
    reduced_chi2: float

    @property
    def ok(self) -> bool:
        return math.isfinite(self.a_kg_s_m3) and math.isfinite(self.u_t_m_s)

    def line(self) -> str:
        if not self.ok:
            return f"Q = a (u*^2 - u_t^2): no fit ({self.points} points)"
        return (f"Q = a (u*^2 - u_t^2) with a = {self.a_kg_s_m3:.3g} +- {self.a_sigma:.2g} kg s/m^3 and"
                f" u_t = {self.u_t_m_s:.3g} +- {self.u_t_sigma:.2g} m/s ({self.points} points,"
                f" reduced chi^2 {self.reduced_chi2:.2g})")


def fit_flux_law(u_star_m_s: Sequence[float], flux_kg_m_s: Sequence[float], sigma: Sequence[float]) -> FluxFit:
    """Fit Q = a (u*^2 - u_t^2); points with a non-finite Q are left out, a non-finite or zero
    sigma is replaced by the median sigma of the others (or 10 % of Q)."""
    u = np.asarray(u_star_m_s, float)
    q = np.asarray(flux_kg_m_s, float)
    s = np.asarray(sigma, float)
    keep = np.isfinite(u) & np.isfinite(q)
    u, q, s = u[keep], q[keep], s[keep]
    n = int(u.size)
    if n < 2:
        return FluxFit(math.nan, math.nan, math.nan, math.nan, n, math.nan)
    good = np.isfinite(s) & (s > 0)
    fill = float(np.median(s[good])) if good.any() else 0.0
    s = np.where(good, s, np.where(fill > 0, fill, 0.1 * np.abs(q) + 1e-12))
    x = u**2
    w = 1.0 / s**2
    design = np.column_stack([x, np.ones_like(x)])
    normal = design.T @ (design * w[:, None])
    coef = np.linalg.solve(normal, design.T @ (w * q))
    cov = np.linalg.inv(normal)
    resid = q - design @ coef
    dof = n - 2
    chi2 = float(np.sum(w * resid**2) / dof) if dof > 0 else math.nan
    if dof > 0 and chi2 > 1:
        cov = cov * chi2
    a, b = float(coef[0]), float(coef[1])
    a_sig = math.sqrt(cov[0, 0])
    if a <= 0 or -b / a <= 0:
        return FluxFit(a, a_sig, math.nan, math.nan, n, chi2)
    ut = math.sqrt(-b / a)
    # u_t = sqrt(-b/a): d u_t / d a = b / (2 a^2 u_t), d u_t / d b = -1 / (2 a u_t)
    grad = np.array([b / (2 * a * a * ut), -1.0 / (2 * a * ut)])
    ut_sig = math.sqrt(float(grad @ cov @ grad))
    return FluxFit(a, a_sig, ut, ut_sig, n, chi2)
