"""Drag laws: force on one particle from the slip velocity and the local gas fraction.

Each law returns the drag coefficient K (kg/s) per particle, so that the force on the
particle is F = K (u_f - u_p). The coupler uses K for the semi-implicit exchange: the
gas sees the implicit sink K u_f and the explicit source K u_p (per cell volume and gas
density), and the particle force is exactly minus what the gas receives.

Laws (w = |u_f - u_p|, A = pi d^2/4, V_p = pi d^3/6):
- di-felice (Di Felice 1994, the seed's):
    Re = alpha rho d w / mu, C_d0 = (0.63 + 4.8 / sqrt(Re))^2,
    chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2),
    F = 0.5 C_d0 rho A alpha^2 w (u_f - u_p) alpha^(-chi)
- schiller-naumann (dilute): Re = rho d w / mu,
    C_d = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, else 0.44; F = 0.5 C_d rho A w (u_f - u_p)
- gidaspow: Ergun for alpha <= 0.8, Wen-Yu above; beta the interphase coefficient per
    mixture volume, F = beta V_p / (1 - alpha) (u_f - u_p):
    Ergun  beta = 150 (1-alpha)^2 mu / (alpha d^2) + 1.75 (1-alpha) rho w / d
    Wen-Yu beta = 0.75 C_d alpha (1-alpha) rho w / d alpha^(-2.65),
           C_d = 24/(alpha Re)(1 + 0.15 (alpha Re)^0.687) (alpha Re < 1000), else 0.44
"""

from __future__ import annotations

from typing import Callable

import numpy as np

RE_FLOOR = 1e-12
"""Re below this is treated as this (Stokes limit; avoids 0/0 at zero slip)."""


def _slip(u_f: np.ndarray, u_p: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.asarray(u_f, float) - np.asarray(u_p, float), axis=-1)


def di_felice_k(w, alpha, d, rho_f, mu_f):
    """K (kg/s) of Di Felice's law; ``w`` slip speed, ``alpha`` gas fraction (arrays)."""
    alpha = np.asarray(alpha, float)
    w = np.maximum(np.asarray(w, float), RE_FLOOR * mu_f / (alpha * rho_f * d))
    re = alpha * rho_f * d * w / mu_f
    cd0 = (0.63 + 4.8 / np.sqrt(re)) ** 2
    chi = 3.7 - 0.65 * np.exp(-((1.5 - np.log10(re)) ** 2) / 2.0)
    area = np.pi * d * d / 4.0
    return 0.5 * cd0 * rho_f * area * w * alpha ** (2.0 - chi)


def _cd_schiller(re):
    re = np.maximum(re, RE_FLOOR)
    return np.where(re < 1000.0, 24.0 / re * (1.0 + 0.15 * re**0.687), 0.44)


def schiller_naumann_k(w, alpha, d, rho_f, mu_f):
    w = np.asarray(w, float)
    re = rho_f * d * w / mu_f
    area = np.pi * d * d / 4.0
    return 0.5 * _cd_schiller(re) * rho_f * area * np.maximum(w, RE_FLOOR * mu_f / (rho_f * d)) * np.ones_like(
        np.asarray(alpha, float)
    )


def gidaspow_k(w, alpha, d, rho_f, mu_f):
    w = np.asarray(w, float)
    alpha = np.clip(np.asarray(alpha, float), 1e-6, 1.0)
    solid = 1.0 - alpha
    vp = np.pi * d**3 / 6.0
    re = rho_f * d * w / mu_f
    ergun = 150.0 * solid**2 * mu_f / (alpha * d * d) + 1.75 * solid * rho_f * w / d
    wen_yu = 0.75 * _cd_schiller(alpha * re) * alpha * solid * rho_f * np.maximum(
        w, RE_FLOOR * mu_f / (rho_f * d)
    ) / d * alpha ** (-2.65)
    beta = np.where(alpha <= 0.8, ergun, wen_yu)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_particle = np.where(solid > 1e-12, beta * vp / solid, 0.0)
    # alpha -> 1: Wen-Yu over (1 - alpha) tends to the single-sphere Schiller-Naumann value
    dilute = schiller_naumann_k(w, alpha, d, rho_f, mu_f)
    return np.where(solid > 1e-12, per_particle, dilute)


LAWS: dict[str, Callable] = {
    "di-felice": di_felice_k,
    "schiller-naumann": schiller_naumann_k,
    "gidaspow": gidaspow_k,
}


def drag_coefficient(law: str, u_f, u_p, alpha, d, rho_f, mu_f) -> np.ndarray:
    """K (kg/s) per particle for gas velocities ``u_f`` and particle velocities ``u_p`` (N, 3)."""
    try:
        fn = LAWS[law]
    except KeyError:
        raise ValueError(f"drag law {law!r} unknown; allowed: {', '.join(LAWS)}") from None
    return fn(_slip(u_f, u_p), alpha, d, rho_f, mu_f)


def drag_force(law: str, u_f, u_p, alpha, d, rho_f, mu_f) -> np.ndarray:
    """F (N) on each particle, (N, 3)."""
    k = drag_coefficient(law, u_f, u_p, alpha, d, rho_f, mu_f)
    return k[:, None] * (np.asarray(u_f, float) - np.asarray(u_p, float))


def terminal_velocity_m_s(law: str, d, rho_p, rho_f, mu_f, g=9.81, alpha=1.0) -> float:
    """Settling speed where drag balances the buoyant weight (bracketed root)."""
    from scipy.optimize import brentq

    vp = np.pi * d**3 / 6.0
    weight = (rho_p - rho_f) * vp * g
    fn = LAWS[law]

    def balance(w):
        return float(fn(np.array([w]), np.array([alpha]), d, rho_f, mu_f)[0] * w - weight)

    hi = 1.0
    while balance(hi) < 0:
        hi *= 2.0
    return brentq(balance, 1e-9, hi, xtol=1e-14, rtol=1e-13)
