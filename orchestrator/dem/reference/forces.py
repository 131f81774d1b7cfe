"""Contact forces, vectorised over contacts, with the laws of the LIGGGHTS deck.

Conventions follow LIGGGHTS 3.8 (``surface_model_default.h``, ``normal_model_hertz.h``,
``normal_model_hooke_stiffness.h``, ``tangential_model_history.h``):

- ``en`` is the unit vector from particle j to particle i (from the wall to the particle),
  ``dn = R_i + R_j - r`` the overlap, ``vn = (v_i - v_j) . en`` (< 0 approaching);
- the contact lever is ``cr = R - dn / 2``; the slip velocity at the contact is
  ``vtr = vt + en x (cr_i w_i + cr_j w_j)``;
- normal force ``Fn = kn dn - gn vn`` (no clamp of the attractive end: ``limitForce`` off).
  ``hooke/stiffness`` with ``absolute_damping on``: kn, gn given. ``hertz``:
  kn = 4/3 Y* sqrt(R* dn), kt = 8 G* sqrt(R* dn),
  gn = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* dn) m*), gt = -2 sqrt(5/6) beta sqrt(kt m*);
- tangential history: ``shear += vtr dt``, then the shear is projected onto the tangent
  plane (no length correction); ``Ft = -kt shear``; when ``kt |shear| > mu |Fn|`` the
  force is scaled down to ``mu |Fn|`` and the shear set to ``-Ft / kt`` (no damping while
  sliding), else ``Ft -= gt vtr``. Torques ``-cr_i en x Ft`` on i and ``-cr_j en x Ft`` on j;
- with friction 0 the deck uses ``tangential no_history``: no tangential force at all.

Arrays are component-major: vectors are (D, P) with D = 2 (x, y; angular velocity is the
z component only, shape (P,)) or D = 3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...scene.contact_theory import hertz_beta
from ...scene import Scene
from ...scene.model import HertzContact

SQRT_FIVE_SIXTHS = math.sqrt(5.0 / 6.0)


@dataclass(frozen=True)
class ContactLaw:
    """The contact law of one kind of contact (particle-particle or particle-wall)."""

    hertz: bool
    meff: float
    reff: float
    friction: float
    # hooke/stiffness
    kn: float = 0.0
    kt: float = 0.0
    gn: float = 0.0
    gt: float = 0.0
    # hertz: kn = kn_c * s, kt = kt_c * s, gn = gn_c * sqrt(s), gt = gt_c * sqrt(s), s = sqrt(reff dn)
    kn_c: float = 0.0
    kt_c: float = 0.0
    gn_c: float = 0.0
    gt_c: float = 0.0

    @property
    def tangential(self) -> bool:
        return self.friction > 0.0


def hertz_moduli(E: float, nu: float) -> tuple[float, float]:
    """LIGGGHTS' Y* and G* for two bodies of the same material (walls are type 1 too)."""
    y_eff = 1.0 / (2.0 * (1.0 - nu**2) / E)
    g_eff = 1.0 / (2.0 * 2.0 * (2.0 - nu) * (1.0 + nu) / E)
    return y_eff, g_eff


def contact_law(scene: Scene, wall: bool) -> ContactLaw:
    p = scene.particles
    m, r = p.mass_kg, p.radius_m
    meff = m if wall else 0.5 * m
    reff = r if wall else 0.5 * r
    c = scene.contact
    if isinstance(c, HertzContact):
        y_eff, g_eff = hertz_moduli(c.youngs_modulus_pa, c.poisson_ratio)
        beta = hertz_beta(c.restitution) if c.restitution < 1.0 else 0.0
        return ContactLaw(
            hertz=True, meff=meff, reff=reff, friction=c.friction,
            kn_c=4.0 / 3.0 * y_eff, kt_c=8.0 * g_eff,
            gn_c=-2.0 * SQRT_FIVE_SIXTHS * beta * math.sqrt(2.0 * y_eff * meff),
            gt_c=-2.0 * SQRT_FIVE_SIXTHS * beta * math.sqrt(8.0 * g_eff * meff),
        )
    return ContactLaw(
        hertz=False, meff=meff, reff=reff, friction=c.friction,
        kn=c.kn_n_m, kt=c.kt_n_m, gn=c.gamman_kg_s, gt=c.gammat_kg_s,
    )


def cross_en(en: np.ndarray, w) -> np.ndarray:
    """en x w; in 2D ``w`` is the z component (P,) and the result is in-plane (2, P)."""
    if en.shape[0] == 2:
        return np.stack((en[1] * w, -en[0] * w))
    return np.stack((
        en[1] * w[2] - en[2] * w[1],
        en[2] * w[0] - en[0] * w[2],
        en[0] * w[1] - en[1] * w[0],
    ))


def en_cross(en: np.ndarray, f: np.ndarray):
    """en x f; in 2D only its z component (P,)."""
    if en.shape[0] == 2:
        return en[0] * f[1] - en[1] * f[0]
    return np.stack((
        en[1] * f[2] - en[2] * f[1],
        en[2] * f[0] - en[0] * f[2],
        en[0] * f[1] - en[1] * f[0],
    ))


def contact_kernel(
    law: ContactLaw,
    en: np.ndarray,
    dn: np.ndarray,
    touch: np.ndarray,
    vr: np.ndarray,
    w_lever: np.ndarray,
    cr: np.ndarray,
    shear: np.ndarray | None,
    dt: float,
    update_history: bool,
):
    """Force on the first body (D, P), the torque factor ``-cr en x Ft`` and the new shear.

    ``dn`` must be >= 0 where ``touch`` and is ignored elsewhere (entries not touching get
    zero force and keep their shear unchanged, as in LIGGGHTS between neighbour builds).
    ``w_lever`` is ``cr_i w_i + cr_j w_j`` (pairs) or ``cr w_i`` (walls).
    Returns (force (D, P), torque on the first body, shear or None).
    """
    vn = np.einsum("ij,ij->j", vr, en)
    if law.hertz:
        dn_c = np.where(touch, dn, 0.0)
        s = np.sqrt(law.reff * dn_c)
        kn = law.kn_c * s
        ss = np.sqrt(s)
        fn = kn * dn_c - (law.gn_c * ss) * vn
        kt = law.kt_c * s
        gt = law.gt_c * ss
    else:
        fn = law.kn * dn - law.gn * vn
        kt = law.kt
        gt = law.gt
    fn = np.where(touch, fn, 0.0)
    force = en * fn
    if not law.tangential:
        torque = np.zeros(dn.shape) if en.shape[0] == 2 else np.zeros(en.shape)
        return force, torque, shear
    vt = vr - en * vn
    vtr = vt + cross_en(en, w_lever)
    if update_history:
        new = shear + vtr * dt
        new -= en * np.einsum("ij,ij->j", new, en)
    else:
        new = shear
    shrmag = np.sqrt(np.einsum("ij,ij->j", new, new))
    ft_shear = kt * shrmag
    ft_fric = law.friction * np.abs(fn)
    slide = ft_shear > ft_fric
    ratio = np.where(slide, ft_fric / np.where(slide, ft_shear, 1.0), 1.0)
    damp = np.where(slide, 0.0, gt)
    ft = -(kt * ratio) * new - damp * vtr
    ft *= touch
    if update_history:
        new = np.where(touch, new * ratio, shear)
    force += ft
    torque = -cr * en_cross(en, ft)
    return force, torque, new
