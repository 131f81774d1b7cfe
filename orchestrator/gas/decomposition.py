"""How the gas case splits over M MPI ranks: blocks of whole vertical columns, cut along x and z.

The bed closures (openfoam/sandTurbulenceModels/bedColumns.C) integrate up every column of cells
each step, so a column must never span two ranks: the mesh is cut along x and z only, never
y, into px * pz blocks holding the same number of whole columns. decomposePar's ``simple``
method does it (n = (px 1 pz), no rotation) when px divides the cells along x and pz those
along z: its equal-count slabs then fall between columns. sandFoam checks it again when it
builds the columns, and stops if one spans two ranks.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import SetupError
from ..inputs.mesh import BlockMesh

DICT = "system/decomposeParDict"
PROCESSOR_GLOB = "processor[0-9]*"


@dataclass(frozen=True)
class Decomposition:
    """px blocks along x times pz along z; rank = bx + px * bz (simple's numbering)."""

    px: int
    pz: int

    def __post_init__(self):
        if self.px < 1 or self.pz < 1:
            raise SetupError(f"gas decomposition {self.px} x {self.pz}: both counts must be >= 1")

    @property
    def ranks(self) -> int:
        return self.px * self.pz

    def fits(self, mesh: BlockMesh) -> bool:
        return mesh.nx % self.px == 0 and mesh.nz % self.pz == 0

    def cells_per_rank(self, mesh: BlockMesh) -> int:
        return mesh.n_cells // self.ranks

    def rank_of_cells(self, mesh: BlockMesh) -> np.ndarray:
        """(n_cells,) the rank of each cell in blockMesh order (x fastest, then y, then z)."""
        ix = np.tile(np.arange(mesh.nx), mesh.ny * mesh.nz)
        iz = np.repeat(np.arange(mesh.nz), mesh.nx * mesh.ny)
        return ix // (mesh.nx // self.px) + self.px * (iz // (mesh.nz // self.pz))

    def context(self) -> dict:
        """The variables of templates/openfoam/system/decomposeParDict.j2."""
        return {"ranks": self.ranks, "px": self.px, "pz": self.pz}


def splits(mesh: BlockMesh, ranks: int) -> list[Decomposition]:
    """Every px x pz = ranks that cuts the mesh into blocks of whole columns."""
    out = [Decomposition(px, ranks // px) for px in range(1, ranks + 1) if ranks % px == 0]
    return [d for d in out if d.fits(mesh)]


def allowed_ranks(mesh: BlockMesh) -> list[int]:
    """The rank counts that split the mesh into equal blocks of whole columns."""
    xs = [p for p in range(1, mesh.nx + 1) if mesh.nx % p == 0]
    zs = [p for p in range(1, mesh.nz + 1) if mesh.nz % p == 0]
    return sorted({a * b for a in xs for b in zs})


def split_problem(mesh: BlockMesh, ranks: int) -> str:
    """Why ``--gas-ranks ranks`` cannot split the mesh ("" when it can)."""
    if not isinstance(ranks, int) or ranks < 1:
        return f"--gas-ranks = {ranks!r}: must be a positive integer"
    if splits(mesh, ranks):
        return ""
    shown = ", ".join(str(r) for r in allowed_ranks(mesh))
    cols = f"{mesh.nx} columns along x" + (f" by {mesh.nz} along z" if mesh.nz > 1 else "")
    return (f"--gas-ranks = {ranks}: the gas mesh ({cols}, cut along x and z only, never y) does not split"
            f" into {ranks} equal blocks of whole columns; allowed: --gas-ranks in {{{shown}}}")


def plan(mesh: BlockMesh, ranks: int) -> Decomposition:
    """The split of the mesh over ``ranks`` with the fewest cut faces; SetupError if none."""
    problem = split_problem(mesh, ranks)
    if problem:
        raise SetupError(problem)
    return min(splits(mesh, ranks), key=lambda d: ((d.px - 1) * mesh.nz + (d.pz - 1) * mesh.nx, d.pz))


def processor_dirs(case: Path) -> list[Path]:
    """processor0, processor1 ... of a decomposed case, in rank order."""
    found = [p for p in Path(case).glob(PROCESSOR_GLOB) if p.is_dir() and p.name[9:].isdigit()]
    return sorted(found, key=lambda p: int(p.name[9:]))


def decompose_dict(scene, ranks: int, mode: str = "coupled") -> str:
    """system/decomposeParDict of the scene's gas case on ``ranks`` ranks (SetupError if the
    mesh does not split so)."""
    from .case import render_template
    from ..inputs.mesh import block_mesh

    split = plan(block_mesh(scene), ranks)
    return render_template("system/decomposeParDict.j2",
                           {"scene_name": scene.name, "mode": mode, **split.context()})


def decompose(profile, case: Path, scene, ranks: int, mode: str, time_name: str) -> None:
    """Write system/decomposeParDict and split the mesh and the fields of ``time_name`` into
    processor*/ (``decomposePar -force``: an earlier decomposition is replaced; log.decomposePar)."""
    from .tools import run_tool

    (Path(case) / DICT).write_text(decompose_dict(scene, ranks, mode))
    run_tool(profile, case, "decomposePar", ["-force", "-time", time_name])


def new_times(case: Path, up_to: str | None = None) -> list[str]:
    """The processors' time directories (processor0's, up to ``up_to``) the case lacks."""
    procs = processor_dirs(case)
    if not procs:
        return []
    have = set(_times(Path(case)))
    limit = float(up_to) if up_to is not None else float("inf")
    return [n for n, t in _times(procs[0]).items() if n not in have and t <= limit * (1 + 1e-12)]


def _times(folder: Path) -> dict[str, float]:
    out = {}
    for d in folder.iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir():
            out[d.name] = t
    return out


def reconstruct(profile, case: Path, up_to: str | None = None) -> None:
    """Merge the processors' time directories not yet in the case (``reconstructPar -newTimes``,
    those up to ``up_to`` when given) into serial ones: what the readers, the VTK export and the
    checkpoints use. Every call of a run appends to the one log.reconstructPar."""
    from .tools import run_tool

    if not new_times(case, up_to):
        return
    args = ["-newTimes"] + (["-time", f":{up_to}"] if up_to is not None else [])
    run_tool(profile, case, "reconstructPar", args, append=True)
