"""The lock of a run (or study) directory: one process at a time writes into it.

``DIR/run.lock`` names the owner (pid, host, command, start time) and the owner holds an
exclusive ``flock`` on it while it lives. The kernel drops a flock when its process ends,
however it ends (kill -9 included), so a lock file whose flock can be taken is stale: one
left on this host is taken over with a message naming the dead pid. One written on another
host is refused, as this host cannot tell whether that process still runs.

    with RunLock(run_dir, "sandstorm run"):
        ...   # RunDirBusy was raised before anything in run_dir was touched
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Optional

from ..errors import RunDirBusy
from ..runtime.process import pid_alive
from .layout import RunDir

LOCK_FILE = RunDir.LOCK
_NO_FLOCK = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)
"""flock errors of file systems without locks: the pid and host in the file decide instead."""


@dataclass(frozen=True)
class Owner:
    pid: int
    host: str
    command: str
    started: str

    def describe(self) -> str:
        return f"pid {self.pid} ({self.command}, host {self.host}, since {self.started})"


def _warn(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


class RunLock:
    """The exclusive lock of one directory, held from :meth:`acquire` to :meth:`release`."""

    def __init__(self, directory: Path | str, command: str = "sandstorm run",
                 echo: Callable[[str], None] = _warn):
        self.directory = Path(directory)
        self.path = self.directory / LOCK_FILE
        self.command = command
        self.echo = echo
        self._fd: Optional[int] = None

    def __enter__(self) -> "RunLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> "RunLock":
        """Take the lock (the directory must exist); RunDirBusy names the live owner."""
        for _ in range(5):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                if self._try_flock(fd) and self._same_file(fd):
                    self._take(fd)
                    return self
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)
        raise RunDirBusy(f"{self.directory}: its lock {LOCK_FILE} keeps changing hands; another process is"
                         " starting or ending in it: try again")

    def _try_flock(self, fd: int) -> bool:
        """True when the flock is ours; RunDirBusy when a live process holds it."""
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            raise self._busy(read_owner(self.path)) from None
        except OSError as exc:
            if exc.errno not in _NO_FLOCK:
                raise
        owner = read_owner(self.path)
        if owner is not None and owner.host == socket.gethostname() and pid_alive(owner.pid):
            raise self._busy(owner)
        return True

    def _same_file(self, fd: int) -> bool:
        """False when the previous owner removed the file between our open and our flock."""
        try:
            return os.stat(self.path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            return False

    def _take(self, fd: int) -> None:
        old = read_owner(self.path)
        host = socket.gethostname()
        if old is not None and old.host != host:
            raise RunDirBusy(f"{self.directory} is locked by pid {old.pid} on host {old.host} ({old.command},"
                             f" since {old.started}); this host cannot tell whether it still runs: if it does"
                             f" not, remove {self.path}")
        if old is not None and old.pid != os.getpid():
            self.echo(f"{self.directory}: taking over the stale lock of pid {old.pid} ({old.command},"
                      f" since {old.started}), which is no longer running")
        me = Owner(os.getpid(), host, self.command, time.strftime("%Y-%m-%d %H:%M:%S"))
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(asdict(me)) + "\n").encode(), 0)
        self._fd = fd

    def _busy(self, owner: Optional[Owner]) -> RunDirBusy:
        who = owner.describe() if owner is not None else "another process (its lock file is being written)"
        return RunDirBusy(f"{self.directory} is in use by {who}: nothing was changed; wait for it to end"
                          " or choose another directory")

    def release(self) -> None:
        """Remove the lock file and drop the flock (safe to call twice)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if self._same_file(fd):
                os.unlink(self.path)
        except OSError:
            pass
        finally:
            os.close(fd)


def read_owner(path: Path) -> Optional[Owner]:
    """The owner a lock file names, None when it is absent, empty or unreadable."""
    try:
        return Owner(**json.loads(Path(path).read_text()))
    except (OSError, ValueError, TypeError):
        return None
