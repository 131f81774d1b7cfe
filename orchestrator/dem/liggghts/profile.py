"""Where LIGGGHTS is and how to launch it: binary, MPI launcher, environment, version."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
from dataclasses import dataclass, field
from functools import lru_cache

from ...errors import SetupError

LAUNCHER_ENV = "SANDSTORM_MPI_LAUNCHER"
INSTALL_HINT = "run `make setup` (installs the Debian packages liggghts, libliggghts-dev, openmpi-bin)"


@dataclass(frozen=True)
class LiggghtsProfile:
    binary: str = "liggghts"
    mpi_ranks: int = 1
    mpi_launcher: tuple[str, ...] = ("mpirun",)
    env: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_environment(cls, ranks: int | None = None) -> "LiggghtsProfile":
        """SANDSTORM_LIGGGHTS overrides the binary, SANDSTORM_MPI_LAUNCHER the launcher (e.g.
        ``srun --exact`` in a SLURM job); ``ranks`` (``--dem-ranks``), else SANDSTORM_LIGGGHTS_NP,
        the rank count."""
        if ranks is None:
            text = os.environ.get("SANDSTORM_LIGGGHTS_NP", "1")
            try:
                ranks = int(text)
            except ValueError:
                raise SetupError(f"SANDSTORM_LIGGGHTS_NP = {text!r}: must be a positive integer") from None
        if ranks < 1:
            raise SetupError(f"DEM ranks = {ranks}: must be a positive integer")
        launcher = tuple(shlex.split(os.environ.get(LAUNCHER_ENV, ""))) or ("mpirun",)
        return cls(binary=os.environ.get("SANDSTORM_LIGGGHTS", "liggghts"), mpi_ranks=ranks, mpi_launcher=launcher)

    def resolved_binary(self) -> str:
        path = shutil.which(self.binary)
        if path is None:
            raise SetupError(f"LIGGGHTS binary '{self.binary}' not found on PATH; {INSTALL_HINT}")
        return path

    def command(self, *args: str) -> list[str]:
        """The argv that runs LIGGGHTS with ``args``; a single rank runs without a launcher.

        LIGGGHTS' output to a file is block-buffered (``thermo_modify flush`` does not reach
        it), so a LIGGGHTS that is killed would lose the last few kilobytes of its log; it runs
        under ``stdbuf -oL`` (line-buffered) when coreutils' stdbuf is there.
        """
        exe = self.resolved_binary()
        line = ["stdbuf", "-oL"] if shutil.which("stdbuf") else []
        return [*self.launch_prefix(), *line, exe, *args]

    def launch_prefix(self) -> list[str]:
        """What goes before a program to run it on ``mpi_ranks`` ranks: nothing for one rank,
        ``mpirun -np P`` (``--allow-run-as-root`` as root), or ``srun ... -n P``."""
        if self.mpi_ranks == 1:
            return []
        first = shutil.which(self.mpi_launcher[0])
        if first is None:
            raise SetupError(f"{self.mpi_ranks} DEM ranks need the MPI launcher '{self.mpi_launcher[0]}',"
                             f" not found on PATH; {INSTALL_HINT}, or set {LAUNCHER_ENV}")
        prefix = [first, *self.mpi_launcher[1:]]
        if os.path.basename(first) == "srun":
            return [*prefix, "-n", str(self.mpi_ranks)]
        prefix += ["-np", str(self.mpi_ranks)]
        if os.geteuid() == 0:
            prefix.append("--allow-run-as-root")
        return prefix

    def environment(self) -> dict[str, str]:
        env = dict(os.environ)
        env.update(self.env)
        env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
        return env

    def version(self) -> str:
        return _version(self.resolved_binary())


@lru_cache(maxsize=4)
def _version(exe: str) -> str:
    try:
        out = subprocess.run([exe, "-log", "none", "-h"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    m = re.search(r"LIGGGHTS \(Version ([^)]*)\)", out) or re.search(r"Version\s+(\S+)", out)
    return m.group(1) if m else "unknown"
