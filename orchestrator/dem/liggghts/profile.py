"""Where LIGGGHTS is and how to launch it: binary, MPI launcher, environment, version."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from functools import lru_cache

from ...errors import SetupError

INSTALL_HINT = "run `make setup` (installs the Debian packages liggghts, libliggghts-dev, openmpi-bin)"


@dataclass(frozen=True)
class LiggghtsProfile:
    binary: str = "liggghts"
    mpi_ranks: int = 1
    mpi_launcher: tuple[str, ...] = ("mpirun",)
    env: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_environment(cls) -> "LiggghtsProfile":
        """SANDSTORM_LIGGGHTS overrides the binary, SANDSTORM_LIGGGHTS_NP the rank count."""
        ranks = os.environ.get("SANDSTORM_LIGGGHTS_NP", "1")
        try:
            n = int(ranks)
        except ValueError:
            raise SetupError(f"SANDSTORM_LIGGGHTS_NP = {ranks!r}: must be a positive integer") from None
        if n < 1:
            raise SetupError(f"SANDSTORM_LIGGGHTS_NP = {n}: must be a positive integer")
        return cls(binary=os.environ.get("SANDSTORM_LIGGGHTS", "liggghts"), mpi_ranks=n)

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
        if self.mpi_ranks == 1:
            return [*line, exe, *args]
        launcher = list(self.mpi_launcher) + ["-np", str(self.mpi_ranks)]
        if os.geteuid() == 0:
            launcher.append("--allow-run-as-root")
        return [*launcher, *line, exe, *args]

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
