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

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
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
                    self.label, total=total, t=0.0, t_end=total * self.dt_s, extra=""
                )
            self._progress.update(self._task, completed=done, t=done * self.dt_s, extra=self._extra())
        elif now - self._last_print > 10.0 or done >= total:
            self._last_print = now
            elapsed = now - self.start
            eta = elapsed * (total - done) / done if done else float("nan")
            print(
                f"[{self.label}] t = {done * self.dt_s:.4g} / {total * self.dt_s:.4g} s"
                f" ({100.0 * done / max(total, 1):.0f}%), elapsed {elapsed:.0f} s, ETA {eta:.0f} s {self._extra()}",
                file=sys.stderr,
                flush=True,
            )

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
