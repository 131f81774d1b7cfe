"""Waiting for the peer's next record: on its doorbell when there is one, else by polling.

``wait_for_file`` returns "ready" when the record exists, "dead" as soon as ``alive()`` says
the peer is gone (asked at every wake-up and at least every ``alive_every_s``), "timeout"
after ``timeout_s``. With a doorbell (``orchestrator.runtime.exchange.doorbell``) it sleeps in the
kernel until the ring; without one it polls the file's existence with a sleep that starts
at ``poll_min_s`` and doubles up to ``poll_max_s``, first sleeping through ``expect_s`` (most
of the last step) so that a long solve costs few wake-ups.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Callable, Literal, Optional

from .doorbell import Doorbell

WaitOutcome = Literal["ready", "timeout", "dead"]


def wait_for_file(
    path: Path,
    timeout_s: float,
    alive: Optional[Callable[[], bool]] = None,
    *,
    bell: Optional[Doorbell] = None,
    poll_min_s: float = 5e-6,
    poll_max_s: float = 2e-4,
    alive_every_s: float = 0.05,
    expect_s: float = 0.0,
) -> WaitOutcome:
    """Wait for ``path`` (see the module docstring)."""
    if bell is not None:
        return _wait_on_bell(os.fspath(path), timeout_s, alive, bell, alive_every_s)
    return _poll(os.fspath(path), timeout_s, alive, poll_min_s, poll_max_s, alive_every_s, expect_s)


def _wait_on_bell(p: str, timeout_s: float, alive: Optional[Callable[[], bool]], bell: Doorbell,
                  alive_every_s: float) -> WaitOutcome:
    exists = os.path.exists
    if exists(p):
        bell.drain()  # the ring of this record, if it came before we looked
        return "ready"
    start = last = time.monotonic()
    while True:
        rung_at = bell.wait(min(alive_every_s, max(0.0, start + timeout_s - time.monotonic())))
        if exists(p):
            bell.woke(rung_at)
            return "ready"
        now = time.monotonic()
        if alive is not None and (math.isfinite(rung_at) or now - last >= alive_every_s):
            last = now
            if not alive():
                return "ready" if exists(p) else "dead"
        if now - start > timeout_s:
            return "timeout"


def _poll(p: str, timeout_s: float, alive: Optional[Callable[[], bool]], poll_min_s: float, poll_max_s: float,
          alive_every_s: float, expect_s: float) -> WaitOutcome:
    exists = os.path.exists
    start = last = time.monotonic()
    while expect_s > 0 and not exists(p):
        chunk = min(expect_s, alive_every_s)
        time.sleep(chunk)
        expect_s -= chunk
        if alive is not None and not alive():
            return "ready" if exists(p) else "dead"
    sleep = poll_min_s
    while True:
        if exists(p):
            return "ready"
        now = time.monotonic()
        if alive is not None and now - last >= alive_every_s:
            last = now
            if not alive():
                return "ready" if exists(p) else "dead"
        if now - start > timeout_s:
            return "timeout"
        time.sleep(sleep)
        if sleep < poll_max_s:
            sleep = min(2.0 * sleep, poll_max_s)
