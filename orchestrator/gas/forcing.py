"""The air's forcing in the gas time directory a restart starts from.

A restart may change the forcing (``gas.friction_velocity_m_s`` or ``gas.top_shear_stress_pa``):
that is how a wind tunnel finds the impact threshold, lowering the wind under transport that is
already going and watching whether it lasts. The time directory the gas continues from holds its
boundary conditions as OpenFOAM wrote them, so the forcing is rewritten there: the top's shear
stress ``tau`` in ``U`` and, for the k-epsilon closures, the top's epsilon (the surface layer's
equilibrium u*^3 / (kappa H)). A value already equal to the scene's is left untouched, so a
restart with the same scene reads back the very file it wrote.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from ..errors import SetupError
from ..scene import Scene
from .case import CaseOptions, num, top_epsilon
from .closure import K_EPSILON_CLOSURES

_TOP_PATCH = re.compile(r"(\n\s*top\s*\{)(.*?)(\n\s*\})", re.S)
_TAU = re.compile(r"(\n\s*tau\s+\()\s*([^\s)]+)(\s+[^)]*\)\s*;)")
_UNIFORM_VALUE = re.compile(r"(\n\s*value\s+uniform\s+)([^\s;]+)(\s*;)")


def _rewrite_top(path: Path, entry: re.Pattern, value: float) -> bool:
    """Set the first number of ``entry`` in the top patch of the field file ``path`` to ``value``;
    True if the file changed."""
    text = path.read_text()
    patch = _TOP_PATCH.search(text)
    found = entry.search(patch.group(2)) if patch else None
    if found is None:
        raise SetupError(f"{path}: no top patch with the entry {entry.pattern!r} to set the forcing in"
                         " (a restart that changes the forcing needs the gas's own time directory)")
    if math.isclose(float(found.group(2)), value, rel_tol=1e-12, abs_tol=0.0):
        return False
    body = patch.group(2)
    body = body[:found.start()] + found.group(1) + num(value) + found.group(3) + body[found.end():]
    path.write_text(text[:patch.start(2)] + body + text[patch.end(2):])
    return True


def set_forcing(time_dir: Path, scene: Scene, options: CaseOptions) -> list[str]:
    """Make the forcing in ``time_dir`` the scene's; the names of the fields rewritten."""
    gas = scene.gas
    changed = []
    if _rewrite_top(Path(time_dir) / "U", _TAU, gas.shear_stress_pa / gas.density_kg_m3):
        changed.append("U")
    if gas.turbulence in K_EPSILON_CLOSURES and _rewrite_top(Path(time_dir) / "epsilon", _UNIFORM_VALUE,
                                                             top_epsilon(scene, options.k_epsilon)):
        changed.append("epsilon")
    return changed
