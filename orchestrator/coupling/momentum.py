"""The momentum exchange of one fluid step, computed by the coupler.

Per particle p in cell c, with K_p the drag law's coefficient (F = K (u_f - u_p)):

    K'_p = K_p / (1 + K_p dt_f / m_p),   w_p = u_p - c_p + g dt_f

K'_p is the drag coefficient of one implicit-Euler step of the drag relaxation, so the
particle's slip can never overshoot however short its response time is against dt_f;
w_p is the velocity the drag relaxes from, including the known body force over the step,
so a particle settling in still air keeps exactly the drag law's terminal velocity.
c_p = u_f(x_p) - U_c is the interpolation correction (zero for cell values, lagged one
step for linear interpolation). The gas solves its momentum with the implicit sink
Ksl_c U_c and the explicit source S_c:

    Ksl_c = sum_p K'_p / (rho_f V_c),   S_c = sum_p K'_p w_p / (rho_f V_c)

and after the gas step the particle force is F_p = K'_p (U_c^{new} - w_p), so
sum_p F_p = rho_f sum_c V_c (Ksl_c U_c^{new} - S_c): particles and gas exchange equal and
opposite momentum every step, to round-off (:func:`momentum_imbalance` checks it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .drag import drag_coefficient
from .interpolation import interpolate
from .voidfraction import VoidFraction, void_fraction


@dataclass(frozen=True)
class GasFeed:
    """What the gas receives for one fluid step, and what the particles' force needs back."""

    alpha: np.ndarray  # (cells,)
    ksl: np.ndarray  # (cells,) 1/s
    source: np.ndarray  # (cells, 3) m/s2
    k_eff: np.ndarray  # (N,) kg/s
    cells: np.ndarray  # (N,)
    relax_from: np.ndarray  # (N, 3) m/s, w_p
    voids: VoidFraction


def prepare_exchange(scene, mesh, volumes, x, v, u_cells, carry=None) -> GasFeed:
    """Void fraction, drag coefficients and the gas's implicit/explicit drag terms.

    ``carry`` (cells, 3; m/s2) is added to the explicit source: the concurrent schedule's
    momentum owed to the gas from the previous step (:func:`lag_carry`).
    """
    c = scene.coupling
    gas = scene.gas
    p = scene.particles
    vf = void_fraction(mesh, x, p.radius_m, model=c.void_fraction, alpha_min=c.alpha_min)
    cells = vf.cell_of_particle
    u_at = interpolate(mesh, u_cells, x, c.velocity_interpolation, cells)
    corr = u_at - u_cells[cells]
    k = drag_coefficient(c.drag_law, u_at, v, vf.alpha[cells], p.diameter_m, gas.density_kg_m3, gas.viscosity_pa_s)
    k_eff = k / (1.0 + k * c.fluid_dt_s / p.mass_kg)
    w = v - corr
    if scene.gravity is not None:
        w = w.copy()
        w[:, 1] -= scene.gravity.acceleration_m_s2 * c.fluid_dt_s
    n_cells = mesh.n_cells
    if c.two_way:
        scale = 1.0 / (gas.density_kg_m3 * volumes)
        ksl = np.bincount(cells, weights=k_eff, minlength=n_cells) * scale
        source = np.column_stack(
            [np.bincount(cells, weights=k_eff * w[:, i], minlength=n_cells) * scale for i in range(3)]
        )
        alpha = vf.alpha
        if carry is not None:
            source = source + carry
    else:
        ksl = np.zeros(n_cells)
        source = np.zeros((n_cells, 3))
        alpha = np.ones(n_cells)
    return GasFeed(alpha, ksl, source, k_eff, cells, w, vf)


def lag_carry(feed: GasFeed, force: np.ndarray, u_cells_new: np.ndarray, rho_f: float, volumes,
              carry_in: np.ndarray) -> np.ndarray:
    """Source (cells, 3; m/s2) that returns to the gas, next step, what this step left unbalanced.

    In the concurrent schedule the particles' force uses the gas velocity of the previous
    step while the gas's implicit sink uses the new one. The difference of this step (the
    gas's gain without the carry it received, plus the particles' gain) is handed back one
    step later, so over a run the exchange is balanced but for the last step's difference.
    """
    n_cells = volumes.shape[0]
    on_particles = np.column_stack(
        [np.bincount(feed.cells, weights=force[:, i], minlength=n_cells) for i in range(3)]
    )
    gas_gain = rho_f * volumes[:, None] * (feed.source - carry_in - feed.ksl[:, None] * u_cells_new)
    return -(on_particles + gas_gain) / (rho_f * volumes[:, None])


def particle_force(feed: GasFeed, u_cells_new: np.ndarray) -> np.ndarray:
    """F_p = K'_p (U_c^new - w_p), (N, 3) in N."""
    return feed.k_eff[:, None] * (u_cells_new[feed.cells] - feed.relax_from)


def momentum_imbalance(feed: GasFeed, force: np.ndarray, u_cells_new: np.ndarray, rho_f: float, volumes) -> float:
    """|sum F_p + (momentum the gas received)| / sum |F_p|: zero to round-off in two-way coupling."""
    gas_gain = rho_f * np.sum(volumes[:, None] * (feed.source - feed.ksl[:, None] * u_cells_new), axis=0)
    total = force.sum(axis=0) + gas_gain
    scale = np.abs(force).sum() + 1e-300
    return float(np.abs(total).max() / scale)
