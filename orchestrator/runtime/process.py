"""External processes that never outlive the orchestrator.

Each solver runs in its own process group; leaving the ``with`` block for any
reason (error, Ctrl-C) terminates the whole group, then kills it if it does not
stop within a grace period. An ``atexit`` hook covers abnormal interpreter exits.
Each solver also keeps the orchestrator's CPU priority (:func:`share_priority`).
"""

from __future__ import annotations

import atexit
import os
import signal
import subprocess
from pathlib import Path
from typing import Mapping, Optional, Sequence

from ..errors import SetupError

_LIVE: set["ManagedProcess"] = set()
GRACE_S = 5.0


class ManagedProcess:
    def __init__(
        self,
        argv: Sequence[str],
        *,
        cwd: Path,
        stdout,
        env: Optional[Mapping[str, str]] = None,
        name: str = "process",
        stdin=subprocess.DEVNULL,
    ):
        self.argv = list(argv)
        self.name = name
        try:
            self.popen = subprocess.Popen(
                self.argv,
                cwd=str(cwd),
                stdout=stdout,
                stderr=subprocess.STDOUT,
                stdin=stdin,
                env=dict(env) if env is not None else None,
                start_new_session=True,
            )
        except OSError as exc:
            raise SetupError(f"cannot start {name} ({' '.join(self.argv)}): {exc}") from None
        _LIVE.add(self)
        share_priority(self.popen.pid)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> Optional[int]:
        return self.popen.returncode

    def poll(self) -> Optional[int]:
        rc = self.popen.poll()
        if rc is not None:
            _LIVE.discard(self)
        return rc

    def wait(self, timeout: Optional[float] = None) -> int:
        rc = self.popen.wait(timeout)
        _LIVE.discard(self)
        return rc

    def stop(self) -> None:
        """Terminate the process group, then kill it after the grace period."""
        if self.popen.poll() is None:
            _signal_group(self.popen.pid, signal.SIGTERM)
            try:
                self.popen.wait(GRACE_S)
            except subprocess.TimeoutExpired:
                _signal_group(self.popen.pid, signal.SIGKILL)
                self.popen.wait()
        else:
            _signal_group(self.popen.pid, signal.SIGKILL)  # stray children of a finished leader
        _LIVE.discard(self)

    def __enter__(self) -> "ManagedProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def own_niceness() -> int:
    """This process's effective niceness: its nice value, or its scheduling group's when higher."""
    niceness = os.nice(0)
    try:
        group = Path("/proc/self/autogroup").read_text().split()
        niceness = max(niceness, int(group[group.index("nice") + 1]))
    except (OSError, ValueError, IndexError):
        pass
    return niceness


def share_priority(pid: int) -> None:
    """Give a child started in a new session this process's niceness for its whole session.

    On Linux with autogroup scheduling each session competes as one group, whatever the nice
    values inside it, so without this ``nice sandstorm run`` would lower the orchestrator but not
    the solvers it starts. Nothing to do at niceness 0 or without autogroups."""
    niceness = own_niceness()
    if niceness <= 0:
        return
    try:
        Path(f"/proc/{pid}/autogroup").write_text(f"{niceness}\n")
    except OSError:
        pass


def exit_text(rc: Optional[int]) -> str:
    """'exited with code 2' or 'was killed by signal 9 (SIGKILL)' for a Popen return code."""
    if rc is None:
        return "stopped answering"
    if rc < 0:
        try:
            name = signal.Signals(-rc).name
        except ValueError:
            name = "?"
        return f"was killed by signal {-rc} ({name})"
    return f"exited with code {rc}"


def pid_alive(pid: int) -> bool:
    """True if the process exists and is not a zombie (from /proc; no psutil)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _signal_group(pid: int, sig: int) -> None:
    try:
        os.killpg(pid, sig)
    except (ProcessLookupError, PermissionError):
        pass


@atexit.register
def _stop_all() -> None:
    for proc in list(_LIVE):
        proc.stop()
