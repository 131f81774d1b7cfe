"""Claiming a run directory for one run: create it, lock it, and settle what it holds.

A directory holding an earlier run (finished, stopped or killed: ``RunDir.previous_run``) is
refused with one line saying which option to give: ``--overwrite`` replaces the run (its
outputs are removed first), ``--restart`` continues it from its checkpoint. The lock
(``orchestrator.rundir.lock``) is taken first, so a directory another run is writing is refused
before anything in it is touched.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from . import checkpoint
from ..errors import RestartError, RunDirError, UsageError
from .layout import RunDir, prepare_run_dir
from .lock import RunLock


def check_run_options(restart: bool, overwrite: bool) -> None:
    """Refuse ``--restart`` with ``--overwrite``: the one continues a run, the other replaces it."""
    if restart and overwrite:
        raise UsageError("--restart and --overwrite exclude each other: --restart continues the run in the"
                         " directory from its checkpoint, --overwrite replaces it with a new run")


@contextmanager
def claimed_run_dir(target: Path, *, restart: bool = False, overwrite: bool = False, restartable: bool = True,
                    command: str = "sandstorm run") -> Iterator[Path]:
    """The run directory, created and locked for the block (orchestrator.rundir.lock). One holding an
    earlier run is refused unless ``overwrite`` (its outputs are removed first) or ``restart``
    (it is continued). Raises before touching anything else in the directory."""
    check_run_options(restart, overwrite)
    target = Path(target)
    if restart and not target.is_dir():
        raise RestartError(f"--restart: run directory {target} does not exist")
    run_dir = prepare_run_dir(target)
    with RunLock(run_dir, command):
        rd = RunDir(run_dir)
        held = rd.previous_run()
        if held is not None and not restart:
            if not overwrite:
                raise RunDirError(_refusal(run_dir, held, restartable))
            rd.clear_run()
        yield run_dir


def _refusal(run_dir: Path, held: str, restartable: bool) -> str:
    """One line: what the directory holds and which option replaces or continues it."""
    options = "give --overwrite to replace it"
    found = checkpoint.latest(run_dir) if restartable else None
    if found is not None:
        _, info = found
        options += f", or --restart to continue it from its checkpoint at t = {info.time_s:g} s"
        if RunDir(run_dir).summary_json.is_file():
            options += " (raise time.duration_s first)"
    elif restartable:
        options += " (it has no checkpoint to --restart from)"
    return f"run directory {run_dir} holds {held}: {options}; or choose another --out"
