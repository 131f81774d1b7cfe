"""Closed forms of the contact laws: effective properties, contact time, restitution.

Used for the derived numbers of a run (``run.json``), for the pre-flight checks and
as the reference the collision tests compare both DEM solvers against.

Conventions follow LIGGGHTS: for two equal spheres m_eff = m/2, R_eff = R/2,
Y_eff = E / (2 (1 - nu^2)); for a sphere on a wall m_eff = m, R_eff = R and, the wall
being of the particles' material (``primitive type 1``), the same Y_eff.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Optional

import numpy as np
from scipy.integrate import solve_ivp

from .particle_file import read_particle_file
from .model import HertzContact, HookeStiffnessContact, Scene

HERTZ_TIME_CONSTANT = 2.0 * 1.4716178209  # 2 * int_0^1 (1 - x^(5/2))^(-1/2) dx


def linear_contact_time_s(kn: float, gamman_abs: float, m_eff: float) -> float:
    """Duration of a linear spring-dashpot contact (overlap back to zero): pi / omega_d."""
    w0sq = kn / m_eff
    zeta_w = gamman_abs / (2.0 * m_eff)
    wd_sq = w0sq - zeta_w**2
    if wd_sq <= 0:
        return math.inf
    return math.pi / math.sqrt(wd_sq)


def linear_restitution(kn: float, gamman_abs: float, m_eff: float) -> float:
    """e = exp(-pi eta / sqrt(4 m_eff k - eta^2)) (the seed's eq. 17 with m_eff)."""
    disc = 4.0 * m_eff * kn - gamman_abs**2
    if disc <= 0:
        return 0.0
    return math.exp(-math.pi * gamman_abs / math.sqrt(disc))


def hertz_effective_modulus(E: float, nu: float) -> float:
    """Y_eff of two bodies of the same material (particle-particle and particle-wall)."""
    return 0.5 * E / (1.0 - nu**2)


def hertz_elastic_contact_time_s(m_eff: float, r_eff: float, y_eff: float, v_impact: float) -> float:
    """Elastic Hertz contact time 2.94 delta_max / v with delta_max from energy balance."""
    delta_max = (15.0 * m_eff * v_impact**2 / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4
    return HERTZ_TIME_CONSTANT * delta_max / v_impact


def hertz_beta(restitution: float) -> float:
    ln_e = math.log(restitution)
    return ln_e / math.sqrt(ln_e**2 + math.pi**2)


@lru_cache(maxsize=256)
def hertz_damped_collision(restitution: float) -> tuple[float, float]:
    """Actual restitution and contact time factor of LIGGGHTS' damped Hertz law.

    LIGGGHTS' damping, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m_eff) with S_n = 2 Y sqrt(R delta),
    does not give exactly the input restitution. In units where delta_max_elastic = v = 1
    the normal equation is x'' + c x^(1/4) x' + (5/4) x^(3/2) = 0 (c from beta); the
    collision is integrated here to 1e-11 relative tolerance. Returns
    (restitution, contact time / (delta_max_elastic / v)). Velocity independent.
    """
    if restitution >= 1.0:
        return 1.0, HERTZ_TIME_CONSTANT
    beta = hertz_beta(restitution)
    # Scaled: x = delta/delta_m, tau = t v / delta_m. k_n delta = (4/3) Y sqrt(R) delta^1.5,
    # (8/15) Y sqrt(R) delta_m^2.5 = m v^2 / 2  =>  spring term (5/4) x^1.5 in scaled units.
    # Damping: gamma = 2 sqrt(5/6) |beta| sqrt(2 Y sqrt(R delta) m); scaled: c x^(1/4) with
    # c = 2 sqrt(5/6) |beta| sqrt(2 * (15/16)) = 2 sqrt(5/6) |beta| sqrt(15/8).
    c = 2.0 * math.sqrt(5.0 / 6.0) * abs(beta) * math.sqrt(15.0 / 8.0)

    def rhs(_t, y):
        x, u = y
        xp = max(x, 0.0)
        return [u, -c * xp**0.25 * u - 1.25 * xp**1.5]

    def leave(_t, y):
        return y[0]

    leave.terminal = True
    leave.direction = -1
    sol = solve_ivp(rhs, (0.0, 50.0), [0.0, 1.0], events=leave, rtol=1e-11, atol=1e-13,
                    first_step=1e-8, max_step=0.01)
    t_end = float(sol.t_events[0][0])
    u_end = float(sol.y_events[0][0][1])
    return -u_end, t_end


def hertz_contact_time_s(m_eff: float, r_eff: float, y_eff: float, v_impact: float, restitution: float) -> float:
    delta_max = (15.0 * m_eff * v_impact**2 / (16.0 * y_eff * math.sqrt(r_eff))) ** 0.4
    return hertz_damped_collision(restitution)[1] * delta_max / v_impact


def rayleigh_time_s(E: float, nu: float, radius: float, density: float) -> float:
    shear = E / (2.0 * (1.0 + nu))
    return math.pi * radius * math.sqrt(density / shear) / (0.1631 * nu + 0.8766)


def characteristic_impact_speed_m_s(scene: Scene) -> float:
    """A conservative impact speed: initial relative speeds, free fall over the box, u*."""
    p = scene.particles
    speeds = [1e-3]
    v0 = np.asarray(p.initial_velocity_m_s)
    speeds.append(2.0 * float(np.linalg.norm(v0)))
    vs = _given_velocities(p)
    if vs is not None:
        spread = np.linalg.norm(vs[:, None, :] - vs[None, :, :], axis=-1).max()
        speeds.append(float(spread))
        speeds.append(float(np.linalg.norm(vs, axis=1).max()))
    if scene.gravity is not None:
        speeds.append(math.sqrt(2.0 * scene.gravity.acceleration_m_s2 * scene.domain.height_y_m))
    if scene.gas is not None:
        speeds.append(3.0 * scene.gas.u_star_m_s)
    return max(speeds)


def _given_velocities(p) -> Optional[np.ndarray]:
    """(N, 3) velocities of the grains a scene gives one by one; None for generated placements."""
    if p.placement == "explicit":
        return np.array([g.velocity_m_s for g in p.explicit], dtype=float)
    if p.placement == "file":
        return np.asarray(read_particle_file(p.file, p.count, "<scene>")[1], dtype=float)
    return None


def contact_numbers(scene: Scene) -> dict[str, float]:
    """Derived contact numbers for run.json and the pre-flight checks."""
    p = scene.particles
    m = p.mass_kg
    r = p.radius_m
    c = scene.contact
    out: dict[str, float] = {
        "particle_mass_kg": m,
        "particle_inertia_kg_m2": p.inertia_kg_m2,
        "effective_mass_pair_kg": m / 2.0,
    }
    dt = scene.time.dem_dt_s
    if isinstance(c, HookeStiffnessContact):
        tc = linear_contact_time_s(c.kn_n_m, c.gamman_kg_s, m / 2.0)
        out.update(
            contact_time_pair_s=tc,
            contact_time_wall_s=linear_contact_time_s(c.kn_n_m, c.gamman_kg_s, m),
            restitution_pair=linear_restitution(c.kn_n_m, c.gamman_kg_s, m / 2.0),
            restitution_wall=linear_restitution(c.kn_n_m, c.gamman_kg_s, m),
            restitution_seed_formula_m_eff_m=linear_restitution(c.kn_n_m, c.gamman_kg_s, m),
        )
    else:
        assert isinstance(c, HertzContact)
        v = characteristic_impact_speed_m_s(scene)
        y_pair = hertz_effective_modulus(c.youngs_modulus_pa, c.poisson_ratio)
        tc = hertz_contact_time_s(m / 2.0, r / 2.0, y_pair, v, c.restitution)
        e_actual, _ = hertz_damped_collision(c.restitution)
        out.update(
            impact_speed_for_contact_time_m_s=v,
            contact_time_pair_s=tc,
            contact_time_wall_s=hertz_contact_time_s(
                m, r, hertz_effective_modulus(c.youngs_modulus_pa, c.poisson_ratio), v, c.restitution
            ),
            restitution_input=c.restitution,
            restitution_pair=e_actual,
            rayleigh_time_s=rayleigh_time_s(c.youngs_modulus_pa, c.poisson_ratio, r, p.density_kg_m3),
        )
        out["dt_over_rayleigh_time"] = dt / out["rayleigh_time_s"]
    out["dt_over_contact_time"] = dt / tc
    return out
