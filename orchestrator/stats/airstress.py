"""Air shear stress from the gas fields (paper eq. 19, Fig. 7).

    tau_yx = alpha_f mu_eff dU/dy,   mu_eff = rho_f (nu + nu_t)

evaluated on the interior horizontal faces of the gas mesh, from x- (and z-)
averaged rows of cells: (alpha_f nu_eff) interpolated linearly from the two cell
centres to the face, dU/dy the difference of the row-mean U_x over the centre
distance. This is the stress the momentum equation of the gas case transmits
(div(alpha_f nu_eff grad U)), so in a steady, horizontally homogeneous state it
equals the imposed top stress minus the drag taken out below the face.

Fields looked for in each time directory of ``<run_dir>/gas/``:

* ``U`` (required),
* the effective kinematic viscosity: ``nuEff``; else ``nut`` + nu; else
  ``k`` and ``epsilon`` with nu_t = 0.09 k^2/epsilon; else, for a laminar
  scene only, nu = mu_f / rho_f,
* the gas volume fraction: ``alpha`` (sandFoam's name), ``alpha.air`` or
  ``voidfraction``; absent means alpha_f = 1 (clear gas), and is reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ResultReadError
from ..scene import Scene
from ..gas.foam_case import FoamCase
from ..inputs.mesh import BlockMesh, block_mesh

ALPHA_NAMES = ("alpha", "alpha.air", "voidfraction")
C_MU = 0.09


def gas_grid(scene: Scene) -> BlockMesh:
    """The cell rows of the scene's block mesh."""
    if scene.gas is None:
        raise ValueError(f"scene {scene.name} has no [gas] section")
    return block_mesh(scene)


@dataclass(frozen=True)
class AirRow:
    """One gas time: row means and the face stress."""

    time: float
    u_rows: np.ndarray  # (ny,) mean U_x per row, m/s
    alpha_rows: np.ndarray  # (ny,)
    nu_eff_rows: np.ndarray  # (ny,) m2/s
    tau_faces: np.ndarray  # (ny - 1,) Pa
    viscosity_source: str
    alpha_source: str


def read_field(path: Path, n: int) -> np.ndarray:
    """A field of a gas time directory (``path`` = time directory / field name)."""
    path = Path(path)
    return FoamCase(path.parent.parent).field(path.parent, path.name, n)


def effective_viscosity(tdir: Path, scene: Scene, n: int) -> tuple[np.ndarray, str]:
    nu = scene.gas.viscosity_pa_s / scene.gas.density_kg_m3
    if (tdir / "nuEff").is_file():
        return read_field(tdir / "nuEff", n), "nuEff"
    if (tdir / "nut").is_file():
        return nu + read_field(tdir / "nut", n), "nu + nut"
    if (tdir / "k").is_file() and (tdir / "epsilon").is_file():
        k = read_field(tdir / "k", n)
        eps = read_field(tdir / "epsilon", n)
        return nu + C_MU * k**2 / np.maximum(eps, 1e-300), "nu + 0.09 k^2/epsilon"
    if scene.gas.turbulence == "laminar":
        return np.full(n, nu), "nu (laminar scene)"
    raise ResultReadError(f"{tdir}: no nuEff, nut or k/epsilon field for a turbulent scene")


def air_row(tdir: Path, time: float, scene: Scene, grid: BlockMesh) -> AirRow:
    n = grid.n_cells
    U = read_field(Path(tdir) / "U", n)
    if U.ndim != 2:
        raise ResultReadError(f"{tdir}/U is not a vector field")
    nu_eff, vsrc = effective_viscosity(Path(tdir), scene, n)
    alpha, asrc = np.ones(n), "absent (alpha_f = 1)"
    for name in ALPHA_NAMES:
        if (Path(tdir) / name).is_file():
            alpha, asrc = read_field(Path(tdir) / name, n), name
            break
    u = grid.by_rows(U[:, 0])
    g = grid.by_rows(alpha * nu_eff)
    tau = face_stress(grid.y_centres, grid.y_faces, u, g, scene.gas.density_kg_m3)
    return AirRow(float(time), u, grid.by_rows(alpha), grid.by_rows(nu_eff), tau, vsrc, asrc)


def face_stress(yc: np.ndarray, yf: np.ndarray, u_rows: np.ndarray, alpha_nu_rows: np.ndarray, rho_f: float) -> np.ndarray:
    """rho_f (alpha nu_eff)_face dU/dy at the interior faces between consecutive rows."""
    w = (yf - yc[:-1]) / (yc[1:] - yc[:-1])
    g_f = (1.0 - w) * alpha_nu_rows[:-1] + w * alpha_nu_rows[1:]
    return rho_f * g_f * np.diff(u_rows) / np.diff(yc)
