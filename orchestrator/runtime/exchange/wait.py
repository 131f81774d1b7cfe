"""Waiting for the peer's next record: one loop, its pause a strategy (the doorbell or polling).

``wait_for_file`` asks, at every wake-up and in this order (sandFoam's ``waitForFile`` asks the
same, docs/exchange-protocol.md):

1. the record exists: "ready";
2. the stop file exists (when one is watched): "stop";
3. ``alive()`` says the peer is gone (asked at every ring and at least every ``alive_every_s``):
   the record and then the stop file are looked for once more, else "dead";
4. ``timeout_s`` has passed: "timeout".

With a doorbell (``orchestrator.runtime.exchange.doorbell``) the pause sleeps in the kernel until
the ring; without one it polls the file's existence with a sleep that starts at ``poll_min_s`` and
doubles up to ``poll_max_s``, first sleeping through ``expect_s`` (most of the last step) so that
a long solve costs few wake-ups.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Callable, Literal, Optional

from .doorbell import Doorbell

WaitOutcome = Literal["ready", "stop", "dead", "timeout"]


class _BellPause:
    """Sleep until the doorbell rings (or ``alive_every_s`` passes)."""

    def __init__(self, bell: Doorbell, alive_every_s: float):
        self.bell, self.alive_every_s = bell, alive_every_s
        self.rung_at = math.nan

    def pause(self, left_s: float) -> bool:
        """Sleep; True when woken by a ring (the peer did something: ask if it lives)."""
        self.rung_at = self.bell.wait(min(self.alive_every_s, max(0.0, left_s)))
        return math.isfinite(self.rung_at)

    def found(self, at_once: bool) -> None:
        if at_once:
            self.bell.drain()  # the ring of this record, if it came before we looked
        else:
            self.bell.woke(self.rung_at)


class _PollPause:
    """Sleep through the expected time in slices, then poll with a doubling sleep."""

    def __init__(self, poll_min_s: float, poll_max_s: float, expect_s: float, alive_every_s: float):
        self.sleep_s, self.poll_max_s = poll_min_s, poll_max_s
        self.expect_s, self.alive_every_s = expect_s, alive_every_s

    def pause(self, left_s: float) -> bool:
        """Sleep; True after a slice of the expected time (ask if the peer lives)."""
        if self.expect_s > 0:
            chunk = min(self.expect_s, self.alive_every_s)
            time.sleep(chunk)
            self.expect_s -= chunk
            return True
        time.sleep(self.sleep_s)
        self.sleep_s = min(2.0 * self.sleep_s, self.poll_max_s)
        return False

    def found(self, at_once: bool) -> None:
        pass


def wait_for_file(
    path: Path,
    timeout_s: float,
    alive: Optional[Callable[[], bool]] = None,
    *,
    bell: Optional[Doorbell] = None,
    stop_file: Optional[Path] = None,
    poll_min_s: float = 5e-6,
    poll_max_s: float = 2e-4,
    alive_every_s: float = 0.05,
    expect_s: float = 0.0,
) -> WaitOutcome:
    """Wait for ``path`` (see the module docstring)."""
    exists = os.path.exists
    p = os.fspath(path)
    stop = os.fspath(stop_file) if stop_file is not None else None
    pause = _BellPause(bell, alive_every_s) if bell is not None else _PollPause(poll_min_s, poll_max_s, expect_s,
                                                                                alive_every_s)
    start = last = time.monotonic()
    woken, at_once = False, True
    while True:
        if exists(p):
            pause.found(at_once)
            return "ready"
        if stop is not None and exists(stop):
            return "stop"
        now = time.monotonic()
        if alive is not None and (woken or now - last >= alive_every_s):
            last = now
            if not alive():
                if exists(p):
                    return "ready"
                return "stop" if stop is not None and exists(stop) else "dead"
        if now - start > timeout_s:
            return "timeout"
        woken = pause.pause(start + timeout_s - now)
        at_once = False
