"""Doorbells: a named pipe per reader, rung by the writer after it renamed a record into place.

A reader blocks in ``poll`` on its bell instead of polling the directory with sleeps: the wait
costs no CPU and ends as soon as the peer rings. The record files stay the truth (atomic by
rename, checked on read); a ring only says "look now", so a lost, late or extra ring is
harmless. Each ring carries the writer's CLOCK_MONOTONIC time (8 bytes, little-endian float64;
the clock is shared by all processes of a Linux machine), from which the reader measures its
wake-up latency.

Both ends open the pipe read-write and non-blocking: opening never blocks or fails for want of
the other end, the reader never sees end-of-file when the writer closes, and a ring into a full
pipe (a reader that has not drained 8,192 rings) is dropped, not blocked on. Where the file
system refuses named pipes, ``make_bells`` says so and both sides poll the directory instead
(``orchestrator.runtime.exchange.wait``).
"""

from __future__ import annotations

import math
import os
import select
import stat
import struct
import time
from pathlib import Path
from typing import Iterable, Optional

BELL_SUFFIX = ".bell"
RING = struct.Struct("<d")
WAIT_ENV = "SANDSTORM_EXCHANGE_WAIT"
WAIT_MODES = ("bell", "poll")


def bells_wanted() -> bool:
    """False when the environment asks to poll (``SANDSTORM_EXCHANGE_WAIT=poll``: a file system
    whose named pipes do not reach the peer, or a comparison of the two ways to wait)."""
    mode = os.environ.get(WAIT_ENV, "bell")
    if mode not in WAIT_MODES:
        from ...errors import SetupError

        raise SetupError(f"environment variable {WAIT_ENV}={mode!r}: allowed values are {', '.join(WAIT_MODES)}")
    return mode == "bell"


def bell_path(directory: Path, reader: str) -> Path:
    """``<directory>/<reader>.bell``: the bell the process ``reader`` waits on."""
    return Path(directory) / f"{reader}{BELL_SUFFIX}"


def make_bells(directory: Path, readers: Iterable[str]) -> bool:
    """Create (afresh) one bell per reader; False when the file system has no named pipes."""
    for reader in readers:
        path = bell_path(directory, reader)
        try:
            path.unlink(missing_ok=True)
            os.mkfifo(path, 0o600)
        except OSError:
            return False
    return True


def is_bell(path: Path) -> bool:
    try:
        return stat.S_ISFIFO(os.stat(path).st_mode)
    except OSError:
        return False


class Doorbell:
    """One end of a bell (the same object rings or waits); counts the wake-ups it measured."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.fd = os.open(self.path, os.O_RDWR | os.O_NONBLOCK)
        self._poll = select.poll()
        self._poll.register(self.fd, select.POLLIN)
        self.wakes = 0
        self.latency_sum_s = 0.0
        self.latency_max_s = 0.0

    @classmethod
    def open(cls, path: Path) -> Optional["Doorbell"]:
        """The bell at ``path`` if there is one (a named pipe), else None (poll instead)."""
        return cls(path) if is_bell(path) else None

    def ring(self) -> None:
        try:
            os.write(self.fd, RING.pack(time.monotonic()))
        except BlockingIOError:
            pass

    def drain(self) -> float:
        """Empty the pipe; returns the latest ring's time (nan when there was none)."""
        latest = math.nan
        while True:
            try:
                chunk = os.read(self.fd, 512 * RING.size)
            except BlockingIOError:
                return latest
            if len(chunk) < RING.size:
                return latest
            latest = RING.unpack_from(chunk, len(chunk) - RING.size)[0]  # rings are atomic 8-byte writes

    def wait(self, timeout_s: float) -> float:
        """Block up to ``timeout_s`` for a ring; returns its time (nan: none came)."""
        if not self._poll.poll(max(0, math.ceil(1e3 * timeout_s))):
            return math.nan
        return self.drain()

    def woke(self, rung_at: float) -> None:
        """Count one wake-up that found the record the ring at ``rung_at`` announced."""
        if math.isfinite(rung_at):
            lag = max(0.0, time.monotonic() - rung_at)
            self.wakes += 1
            self.latency_sum_s += lag
            self.latency_max_s = max(self.latency_max_s, lag)

    def stats(self) -> dict:
        return {"wakes": self.wakes, "latency_mean_s": self.latency_sum_s / self.wakes if self.wakes else math.nan,
                "latency_max_s": self.latency_max_s}

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
