"""The gas closures a scene can ask for, and the constants each one implies.

``k-epsilon``: the standard single-phase model (Launder & Spalding 1972) on the interstitial
velocity. ``k-epsilon-two-phase``: the same equations with the drag damping of k and epsilon
of SedFoam (Chauchat et al. 2017, Geosci. Model Dev. 10, 4367) and a length-scale limiter at
the bed. ``mixing-length``: nu_t = l^2 |S|, the length integrated up each column of cells
(Li & Sawamoto 1995 from the solid fraction; Duran, Andreotti & Claudin 2012 from the air
velocity). The closures themselves are the OpenFOAM library libsandTurbulenceModels (openfoam/sandTurbulenceModels/), which sandFoam is linked with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..scene.model import K_EPSILON_CLOSURES

KAPPA = 0.41
"""von Karman constant of the mixing-length closures (Duran et al. 2012 use 0.4; 0.41 is the
value of the clear-air log-law tests)."""

PHI_MAX = 0.55
"""Solid fraction at which the Li & Sawamoto mixing length stops growing (random packing of the
bed; the 2D slab of spheres packs at about 0.55-0.6 solid volume per cell volume)."""

R_C = 7.0
"""Duran, Andreotti & Claudin 2012: the Reynolds number of the viscous damping of the length."""

RAS_MODEL_NAMES = {
    "k-epsilon": "kEpsilon",
    "k-epsilon-two-phase": "twoPhaseKEpsilon",
    "mixing-length": "bedMixingLength",
}
"""The RASModel of constant/turbulenceProperties for each closure (the last two are sandFoam's)."""
MIXING_LENGTH_FORMS = {"solid-fraction": "solidFraction", "air-velocity": "airVelocity"}
BED_AWARE_CLOSURES = ("k-epsilon-two-phase", "mixing-length")


@dataclass(frozen=True)
class KEpsilonCoeffs:
    """Standard k-epsilon coefficients (Launder & Spalding 1972; v1912's defaults)."""

    Cmu: float = 0.09
    C1: float = 1.44
    C2: float = 1.92
    C3: float = 0.0
    sigmak: float = 1.0
    sigmaEps: float = 1.3

    @property
    def kappa(self) -> float:
        """The von Karman constant these coefficients imply in a log layer."""
        return math.sqrt((self.C2 - self.C1) * self.sigmaEps * math.sqrt(self.Cmu))

    @classmethod
    def consistent_with_kappa(cls, kappa: float = KAPPA) -> "KEpsilonCoeffs":
        """Standard coefficients but sigmaEps = kappa^2/((C2-C1) sqrt(Cmu)) (Richards & Hoxey 1993)."""
        base = cls()
        return replace(base, sigmaEps=kappa**2 / ((base.C2 - base.C1) * math.sqrt(base.Cmu)))


@dataclass(frozen=True)
class TwoPhaseCoeffs:
    """SedFoam's drag damping of k and epsilon (twophasekEpsilon, Chauchat et al. 2017)."""

    B: float = 0.25
    """t_mf = exp(-B St): the fraction of the particles' fluctuation that follows the gas's."""
    C3eps: float = 1.2
    """the epsilon sink is C3eps times the k sink rate."""


def is_turbulent(turbulence: str) -> bool:
    return turbulence != "laminar"


def log_law_kappa(turbulence: str) -> float | None:
    """The von Karman constant of the log layer the closure produces (None when laminar)."""
    if turbulence in K_EPSILON_CLOSURES:
        return KEpsilonCoeffs().kappa
    if turbulence == "mixing-length":
        return KAPPA
    return None
