"""The exchange directory between two processes of a coupled run, seen from one of them.

Both exchanges of a run use it: the coupler and sandFoam (``orchestrator.gas.exchange``), the
coupler and the LIGGGHTS worker (``orchestrator.dem.liggghts.exchange``). It holds the records of
each fluid step (``orchestrator.runtime.exchange.records``), a ``stop`` file, and one doorbell per
reader (``<reader>.bell``; without them both sides poll); each side rings the other's bell after
writing and waits on its own (``orchestrator.runtime.exchange.wait``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Optional

from .doorbell import BELL_SUFFIX, Doorbell, bell_path, bells_wanted, make_bells
from .records import STOP_FILE, step_file
from .wait import WaitOutcome, wait_for_file

STALE_SUFFIXES = (".bin", ".tmp", ".json", ".pid", BELL_SUFFIX)
"""What ``prepare`` clears: records, temporaries, set-up files, pid files and bells of an earlier run."""


class ExchangeDirectory:
    """One side (``me``) of the exchange with ``peer`` in ``directory``."""

    def __init__(self, directory: Path, me: str, peer: str):
        self.dir = Path(directory)
        self.me, self.peer = me, peer
        self.inbox: Optional[Doorbell] = None
        """the bell this side waits on, rung by the peer (None: poll the directory)"""
        self.outbox: Optional[Doorbell] = None
        """the peer's bell, rung by this side"""

    def record(self, kind: str, step: int) -> Path:
        return self.dir / step_file(kind, step)

    @property
    def stop_file(self) -> Path:
        return self.dir / STOP_FILE

    def prepare(self, bells: Optional[bool] = None) -> None:
        """(The side that starts the other.) The directory emptied of an earlier run's files
        (stale records would confuse a new one), with both bells where the file system allows."""
        self.close()
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in self.dir.iterdir():
            if (f.is_file() or f.is_fifo()) and (f.name == STOP_FILE or f.name.endswith(STALE_SUFFIXES)):
                f.unlink()
        if bells_wanted() if bells is None else bells:
            make_bells(self.dir, (self.me, self.peer))
        self.open_bells()

    def open_bells(self) -> None:
        """Open this side's two bells where the directory has them."""
        self.inbox = Doorbell.open(bell_path(self.dir, self.me))
        self.outbox = Doorbell.open(bell_path(self.dir, self.peer))

    def write_atomic(self, name: str, text: str) -> Path:
        """A small text file, written under a temporary name and renamed into place."""
        path = self.dir / name
        tmp = self.dir / f".{name}.tmp"
        tmp.write_text(text)
        os.replace(tmp, path)
        return path

    def ring(self) -> None:
        if self.outbox is not None:
            self.outbox.ring()

    def request_stop(self) -> None:
        """Ask the peer to stop: the stop file, rung like a record."""
        self.write_atomic(STOP_FILE, "stop\n")
        self.ring()

    def wait(self, path: Path, timeout_s: float, alive: Optional[Callable[[], bool]] = None, *,
             watch_stop: bool = False, expect_s: float = 0.0) -> WaitOutcome:
        """Wait for the peer's record ``path`` on this side's bell (or by polling); with
        ``watch_stop`` a stop file ends the wait too ("stop")."""
        return wait_for_file(path, timeout_s, alive, bell=self.inbox,
                             stop_file=self.stop_file if watch_stop else None, expect_s=expect_s)

    def bell_stats(self) -> dict:
        return self.inbox.stats() if self.inbox is not None else {}

    def close(self) -> None:
        for bell in (self.inbox, self.outbox):
            if bell is not None:
                bell.close()
        self.inbox = self.outbox = None
