"""The reference DEM: a vectorised NumPy soft-sphere solver with the LIGGGHTS deck's laws.

It exists to check LIGGGHTS (same scene, same initial state, same contact laws and
integrator, so trajectories agree step by step until chaos separates them) and to run
without LIGGGHTS installed. ``ReferenceDem`` is the :class:`DemSolver`;
``ReferenceEngine`` the state a coupler advances with ``step(n)``.
"""

from .engine import ReferenceEngine
from .solver import ReferenceDem

__all__ = ["ReferenceDem", "ReferenceEngine"]
