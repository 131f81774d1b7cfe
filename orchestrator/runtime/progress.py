"""Progress display for long runs: simulated time, steps, ETA; silent for short runs."""

from __future__ import annotations

import sys
import time
from typing import Optional

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

SHOW_AFTER_S = 2.0


class RunProgress:
    """A (done, total) callback that shows a bar once a run has lasted a couple of seconds."""

    def __init__(self, label: str, dt_s: float, enabled: Optional[bool] = None, extra=None):
        self.label = label
        self.dt_s = dt_s
        # a live bar needs a terminal; anywhere else (a log file, nohup) a line every 10 s
        self.enabled = (sys.stderr.isatty() if enabled is None else enabled) and sys.stderr.isatty()
        self.start = time.perf_counter()
        self.extra = extra
        self._progress: Optional[Progress] = None
        self._task = None
        self._last_print = 0.0
        self._shown = False
        self._finished = False
        self._first: Optional[int] = None  # steps done at the first call (a restart starts late)

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if self._first is None:
            self._first = done
        if now - self.start < SHOW_AFTER_S and not self._shown:
            return
        if done >= total and self._finished:
            return
        self._shown = True
        self._finished = done >= total
        if self.enabled:
            if self._progress is None:
                self._progress = Progress(
                    TextColumn("[bold]{task.description}"),
                    BarColumn(),
                    TextColumn("t = {task.fields[t]:.4g} / {task.fields[t_end]:.4g} s"),
                    TextColumn("{task.fields[extra]}"),
                    TimeElapsedColumn(),
                    TextColumn("ETA"),
                    TimeRemainingColumn(),
                    console=Console(stderr=True),
                    transient=False,
                )
                self._progress.start()
                self._task = self._progress.add_task(
                    self.label, total=total, completed=self._first, t=0.0, t_end=total * self.dt_s, extra=""
                )
            self._progress.update(self._task, completed=done, t=done * self.dt_s, extra=self._extra())
        elif now - self._last_print > 10.0 or done >= total:
            self._last_print = now
            elapsed = now - self.start
            print(
                f"[{self.label}] t = {done * self.dt_s:.4g} / {total * self.dt_s:.4g} s"
                f" ({100.0 * done / max(total, 1):.0f}%), elapsed {clock(elapsed)},"
                f" ETA {self.eta(done, total, elapsed)} {self._extra()}",
                file=sys.stderr,
                flush=True,
            )

    def eta(self, done: int, total: int, elapsed_s: float) -> str:
        """Time left at the pace of this run so far (from where it started, for a restart)."""
        gained = done - (self._first or 0)
        if gained <= 0 or elapsed_s <= 0:
            return "unknown"
        return clock(elapsed_s * (total - done) / gained)

    def _extra(self) -> str:
        return self.extra() if self.extra else ""

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None

    def __enter__(self) -> "RunProgress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def clock(seconds: float) -> str:
    """Seconds as ``42 s``, ``12 min 5 s`` or ``3 h 20 min``."""
    s = int(round(seconds))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s"
    return f"{s // 3600} h {s % 3600 // 60} min"
