"""The gas a coupled run starts from: the developed wind of the scene's forcing over the bed.

Starting the air at rest spends the first part of a run spinning up the boundary layer (a
realistic u* = 0.5 m/s scene still had 1.8 m/s at the top after 0.65 s, against ~12 m/s of
the log law), and starts the mixing length with a zero eddy viscosity under the imposed top
stress. A coupled run instead starts from the log law of its closure over the initial bed:

    U(y) = (u*/kappa) ln(1 + (y - y_s)/z0)  above the bed surface y_s, 0 below
    nu_t = kappa u* (y - y_s + z0),  k = u*^2/sqrt(Cmu),  epsilon = u*^3/(kappa (y - y_s + z0))

with z0 = d/30 (Bagnold's grain roughness) and the kappa of the closure in force. y_s is the
top of the packed bed the grains make: the smaller of the highest grain top and the height
of the mobile grains packed at the solid fraction PHI_MAX over the floor or the frozen grains
(grains released as a cloud fall onto that bed). The closure then relaxes this profile to its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..initial.placement import initial_state
from ..scene import Scene
from .closure import K_EPSILON_CLOSURES, PHI_MAX, KEpsilonCoeffs, is_turbulent, log_law_kappa
from ..inputs.mesh import block_mesh

BAGNOLD_Z0_DIAMETERS = 1.0 / 30.0
"""Roughness length of a quiescent grain bed, z0 = d/30 (Bagnold 1941)."""


@dataclass(frozen=True)
class DevelopedStart:
    fields: dict
    """initial fields for render_case: U, and nut / k / epsilon as the closure solves them"""
    record: dict
    """what run.json states about the start"""


def bed_surface_m(scene: Scene, positions_m: np.ndarray, frozen: np.ndarray | None = None) -> float:
    """Height of the initial bed surface (m): see the module docstring. Frozen grains stay where
    they are: the mobile grains pack on top of the highest of them."""
    p = scene.particles
    if positions_m.size == 0:
        return 0.0
    y = positions_m[:, 1]
    frozen = np.zeros(y.size, dtype=bool) if frozen is None else np.asarray(frozen, dtype=bool)
    grains_top = float(y.max() + p.radius_m)
    if frozen.all():
        return grains_top
    floor = float(y[frozen].max() + p.radius_m) if frozen.any() else 0.0
    solid_volume = int((~frozen).sum()) * p.mass_kg / p.density_kg_m3
    packed = floor + solid_volume / (PHI_MAX * scene.domain.length_x_m * scene.depth_m)
    return min(grains_top, packed)


def developed_start(scene: Scene, positions_m: np.ndarray, frozen: np.ndarray | None = None) -> DevelopedStart | None:
    """The log-law start of a coupled scene's gas, or None (gas-only scenes, still or laminar air)."""
    gas = scene.gas
    if scene.coupling is None or gas is None or not is_turbulent(gas.turbulence) or gas.u_star_m_s <= 0:
        return None
    if resolved_initial_state(scene) == "rest":
        return None
    kappa = log_law_kappa(gas.turbulence)
    u_star = gas.u_star_m_s
    z0 = BAGNOLD_Z0_DIAMETERS * scene.particles.diameter_m
    y_s = bed_surface_m(scene, positions_m, frozen)
    y = block_mesh(scene).centres()[:, 1]
    above = np.maximum(y - y_s, 0.0)
    u = np.zeros((y.size, 3))
    u[:, 0] = np.where(y > y_s, u_star / kappa * np.log1p(above / z0), 0.0)
    fields = {"U": u, "nut": kappa * u_star * (above + z0)}
    if gas.turbulence in K_EPSILON_CLOSURES:
        cmu = KEpsilonCoeffs().Cmu
        fields["k"] = np.full(y.size, u_star**2 / math.sqrt(cmu))
        fields["epsilon"] = u_star**3 / (kappa * (above + z0))
    record = {
        "kind": "log-law",
        "formula": "U = (u*/kappa) ln(1 + (y - y_s)/z0) above y_s, 0 below; nu_t = kappa u* (y - y_s + z0)",
        "bed_surface_m": y_s,
        "z0_m": z0,
        "kappa": kappa,
        "friction_velocity_m_s": u_star,
        "closure": gas.turbulence,
    }
    return DevelopedStart(fields, record)


def resolved_initial_state(scene: Scene) -> str:
    """The scene's gas.initial_state, or its closure's default: the log law, but rest for the
    single-phase k-epsilon (from the log-law start over a resting bed its k diverged within 0.1 s,
    at both fluid steps tried; from rest it ran stably)."""
    gas = scene.gas
    if gas.initial_state is not None:
        return gas.initial_state
    return "rest" if gas.turbulence == "k-epsilon" else "log-law"


def scene_start(scene: Scene) -> DevelopedStart | None:
    """The developed start of the scene's gas over its own initial grains (see developed_start)."""
    if scene.coupling is None or scene.gas is None:
        return None
    state = initial_state(scene)
    return developed_start(scene, state.position_m, state.frozen)
