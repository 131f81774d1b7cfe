"""Stability limits and the finding a check reports, shared by the pre-flight and the watchdog.

A bottom-layer module: ``preflight`` grades a scene against these limits before a run,
``watchdog`` uses the same numbers on the states of a live run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

DT_ERROR_FRACTION = 1.0 / 4.0
"""dt above t_c/4: a contact spans fewer than 4 steps and energy is not conserved."""
DT_WARN_FRACTION = 1.0 / 10.0
RAYLEIGH_ERROR_FRACTION = 1.0
RAYLEIGH_WARN_FRACTION = 0.3
OVERLAP_ERROR = 0.5
"""Peak overlap at the characteristic impact speed, in diameters: particles pass through."""
OVERLAP_WARN = 0.1
CFL_ERROR = 1.0
CFL_WARN = 0.5
SMOOTHED_MIN_HEIGHT_D = 0.25
"""Lowest fluid cell height, in diameters, the smoothed void fraction accepts (a grain spans four rows)."""
DEEP_BED_DIAMETERS = 6.0
"""A mobile bed deeper than this (in diameters) under k-epsilon air gets a warning: the model's
wind origin sinks below the bed surface (measured in docs/seed-2010: z0 grows with the depth)."""
DENSE_SLAB_FRACTION = 0.6
"""Solid fraction of a dense bed in the slab (2D: area fraction 0.9 of spheres, times 2/3)."""
LOG_LAW_SPEED_FACTOR = 30.0
"""U_max ~ 30 u*: a generous bound of the log-law speed at the domain top."""


@dataclass(frozen=True)
class Finding:
    """One problem a check found: an error refuses the run, a warning is printed."""

    level: Literal["error", "warning"]
    code: str
    message: str

    def line(self) -> str:
        return f"{self.level}: [{self.code}] {self.message}"
