"""Running OpenFOAM programs in a case: the argv (serial or on N MPI ranks) and log.<tool>."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path
from typing import Sequence

from ..errors import SetupError, SolverFailed
from .profile import OpenFOAMProfile, gas_launch_prefix


def launch_command(profile: OpenFOAMProfile, ranks: int, argv: Sequence[str]) -> list[str]:
    """``argv`` on ``ranks`` MPI ranks: as is for one; for more, ``-parallel`` under
    SANDSTORM_GAS_LAUNCHER when set (e.g. ``srun --exact --mpi=pmix -n M`` in a SLURM job),
    else under the profile's ``mpirun -np M``. sandFoam takes the whole MPI world, so it has a
    launch of its own, never one MPMD launch with LIGGGHTS."""
    prefix = gas_launch_prefix()
    if ranks == 1:
        return [*prefix, *argv]
    if prefix:
        return [*prefix, *argv, "-parallel"]
    return profile.mpi_command(ranks, argv)


def tool_env(profile: OpenFOAMProfile, case: Path) -> dict[str, str]:
    env = profile.env()
    env["PWD"] = os.path.abspath(case)  # OpenFOAM warns when PWD is not the working directory
    return env


def run_tool(profile: OpenFOAMProfile, case: Path, tool: str, args: Sequence[str] = (), *, ranks: int = 1,
             log_name: str | None = None, append: bool = False) -> float:
    """Run an OpenFOAM program (a stock tool, or sandFoam under the gas launcher) in ``case``
    and wait for it; its output goes to ``log.<tool>`` (``append``: after what an earlier call of the run wrote).
    Returns the wall time; SolverFailed with the log's tail when it exits non-zero."""
    if tool == "sandFoam":
        cmd = launch_command(profile, ranks, [str(profile.sandfoam), "-case", str(case), *args])
    else:  # the stock tools (blockMesh, decomposePar ...) run here, serially unless asked
        argv = [str(profile.tool(tool)), "-case", str(case), *args]
        cmd = profile.mpi_command(ranks, argv) if ranks > 1 else argv
    log = Path(case) / (log_name or f"log.{tool}")
    t0 = time.perf_counter()
    with open(log, "a" if append else "w") as fh:
        try:
            rc = subprocess.run(cmd, cwd=case, env=tool_env(profile, case), stdout=fh,
                                stderr=subprocess.STDOUT).returncode
        except OSError as exc:
            raise SetupError(f"cannot run {cmd[0]}: {exc}") from None
    wall = time.perf_counter() - t0
    if rc != 0:
        raise SolverFailed(tool, f"exit code {rc}", command=cmd, run_dir=Path(case), log_file=log)
    return wall
