"""Particle Reynolds stress (paper eq. 15, Fig. 6).

    R_xy = -rho_m <u'v'>,  rho_m = (particle mass in the bin per snapshot) / bin volume

bin volume = L_x * dy * depth (depth = d_p in 2D). Positive R_xy carries the
wind's streamwise momentum downward (particles moving down, v' < 0, are on
average faster, u' > 0, so <u'v'> < 0).
"""

from __future__ import annotations

import numpy as np

from .sampling import K
from .velocity import _div, fluctuation_moments


def bulk_density(sums: np.ndarray, snapshots, bin_volume_m3: np.ndarray) -> np.ndarray:
    """rho_m in kg/m3 (0 in empty bins)."""
    s = np.asarray(snapshots, dtype=float)[..., None]
    return np.nan_to_num(_div(sums[..., K["m"]], s)) / bin_volume_m3


def reynolds_stress(sums: np.ndarray, snapshots, bin_volume_m3: np.ndarray) -> np.ndarray:
    """R_xy in Pa; 0 in empty bins (no particles carry no stress)."""
    uv = np.nan_to_num(fluctuation_moments(sums)["uv"])
    return -bulk_density(sums, snapshots, bin_volume_m3) * uv
