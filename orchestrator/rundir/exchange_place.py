"""Where a coupled run's exchange records live: in memory when the machine has a tmpfs.

Every fluid step writes, renames, reads and deletes four records; on a disk file system the
journal makes a 600 kB record cost ~1.5 ms to write, on ``/dev/shm`` ~0.17 ms
(docs/coupling-speed.md). So a run exchanges through
``/dev/shm/sandstorm-<uid>/<coupler pid>-<run name>-<hash>/{gas,dem}`` when ``/dev/shm`` is a
writable directory, and through its run directory otherwise (``<run>/gas/exchange`` and
``<run>/exchange-dem``), or when ``SANDSTORM_EXCHANGE_ROOT=run``; any other value of that
variable names the directory to use instead of ``/dev/shm`` (e.g. a node-local disk of a
cluster). The directory is removed when the run ends; one left by a coupler that was killed
is removed by the next run on the machine (its pid no longer lives). Nothing a run keeps
is ever written there: records are consumed as they come.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..runtime.process import pid_alive
from .layout import RunDir

MEMORY_ROOT = Path("/dev/shm")
ROOT_ENV = "SANDSTORM_EXCHANGE_ROOT"
GAS_EXCHANGE_IN_CASE = "exchange"


@dataclass(frozen=True)
class ExchangePlace:
    """The two exchange directories of one run, and whether they are the run's own."""

    gas: Path
    dem: Path
    scratch: Optional[Path] = None
    """the per-run directory outside the run directory, removed by ``release``"""

    def release(self) -> None:
        if self.scratch is not None:
            shutil.rmtree(self.scratch, ignore_errors=True)

    def describe(self) -> str:
        return str(self.scratch) if self.scratch is not None else "the run directory"


def in_run_dir(run_dir: Path) -> ExchangePlace:
    rd = RunDir(Path(run_dir).resolve())
    return ExchangePlace(gas=rd.gas / GAS_EXCHANGE_IN_CASE, dem=rd.dem_exchange)


def place_for(run_dir: Path, coupler_pid: Optional[int] = None) -> ExchangePlace:
    """The exchange directories of a run in ``run_dir`` (see the module docstring)."""
    choice = os.environ.get(ROOT_ENV, "")
    if choice == "run":
        return in_run_dir(run_dir)
    root = Path(choice) if choice else MEMORY_ROOT
    if not (root.is_dir() and os.access(root, os.W_OK | os.X_OK)):
        return in_run_dir(run_dir)
    mine = root / f"sandstorm-{os.getuid()}"
    try:
        mine.mkdir(mode=0o700, exist_ok=True)
        remove_stale(mine)
        pid = os.getpid() if coupler_pid is None else coupler_pid
        full = Path(run_dir).resolve()
        scratch = mine / f"{pid}-{full.name}-{hashlib.sha1(str(full).encode()).hexdigest()[:8]}"
        shutil.rmtree(scratch, ignore_errors=True)
        scratch.mkdir()
    except OSError:
        return in_run_dir(run_dir)
    return ExchangePlace(gas=scratch / "gas", dem=scratch / "dem", scratch=scratch)


def remove_stale(parent: Path) -> None:
    """Remove the exchange directories of couplers that no longer live."""
    for d in parent.iterdir():
        pid = d.name.split("-", 1)[0]
        if d.is_dir() and pid.isdigit() and not pid_alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)
