"""Start a coupled run as its own process and hurt it: a signal to one of its processes, or a
file system that fills up under it (a tmpfs mounted on the run directory, ``mount -t tmpfs``)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ...runtime.process import pid_alive
from ...rundir.layout import RunDir

LIVE_WITHIN_S = 120.0
STOP_WITHIN_S = 30.0
"""a run must exit this long after its fault (the coupler's own grace is 5 s per solver)"""
GONE_WITHIN_S = 10.0
"""its solvers must be gone this long after the coupler exited (they watch its pid)"""
ROOMY = "512m"
"""the tmpfs's size once the disk is "freed" for the restart"""
SIGNALS = {"kill-coupler": ("coupler", signal.SIGKILL), "kill-worker": ("dem", signal.SIGKILL),
           "kill-sandfoam": ("sandFoam", signal.SIGKILL), "term-coupler": ("coupler", signal.SIGTERM)}


@dataclass
class Started:
    proc: subprocess.Popen
    run_dir: Path
    stderr: Path
    t0: float


def run_argv(scene: Path, run_dir: Path, dem: str, *extra: str) -> list[str]:
    return [sys.executable, "-m", "orchestrator.cli", "run", str(scene), "--out", str(run_dir), "--dem", dem,
            "--no-progress", *extra]


def start(scene: Path, run_dir: Path, dem: str, log: Path, *extra: str) -> Started:
    """``sandstorm run`` in its own session, its output to ``log`` (.out, .err)."""
    out = open(log.with_suffix(".out"), "w")
    err = open(log.with_suffix(".err"), "w")
    with out, err:
        proc = subprocess.Popen(run_argv(scene, run_dir, dem, *extra), stdout=out, stderr=err,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    return Started(proc, run_dir, log.with_suffix(".err"), time.monotonic())


def wait_live(run: Started) -> Optional[dict]:
    """The run's pids.json once both solvers are up; None if the run ended first."""
    pids_file = RunDir(run.run_dir).pids_json
    deadline = time.monotonic() + LIVE_WITHIN_S
    while time.monotonic() < deadline:
        if pids_file.is_file():
            try:
                return json.loads(pids_file.read_text())
            except ValueError:
                pass
        if run.proc.poll() is not None:
            return None
        time.sleep(0.02)
    raise TimeoutError(f"{run.run_dir}: no pids.json within {LIVE_WITHIN_S:g} s")


def wait_gone(path: Path, within_s: float) -> float:
    """The clock (time.monotonic) when ``path`` no longer exists."""
    deadline = time.monotonic() + within_s
    while path.exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    return time.monotonic()


def send(kind: str, pids: dict) -> bool:
    """Signal the process the fault names; False if it had already exited."""
    who, sig = SIGNALS[kind]
    pid = pids.get(who)
    if not pid or not pid_alive(pid):
        return False
    os.kill(pid, sig)
    return True


def wait_exit(run: Started, within_s: float = STOP_WITHIN_S) -> tuple[Optional[int], str]:
    """(exit code, stderr); the code is None when the run did not exit in time (it is killed)."""
    try:
        rc = run.proc.wait(within_s)
    except subprocess.TimeoutExpired:
        run.proc.kill()
        run.proc.wait()
        rc = None
    return rc, run.stderr.read_text(errors="replace")


def left_behind(pids: dict) -> list[str]:
    """The processes of ``pids`` still alive after a grace; they are then killed (this campaign
    started them)."""
    names = [n for n in ("coupler", "sandFoam", "dem") if pids.get(n)]
    deadline = time.monotonic() + GONE_WITHIN_S
    while time.monotonic() < deadline and any(pid_alive(pids[n]) for n in names):
        time.sleep(0.05)
    left = [n for n in names if pid_alive(pids[n])]
    for n in left:
        try:
            os.kill(pids[n], signal.SIGKILL)
        except ProcessLookupError:
            pass
    return left


class Tmpfs:
    """A tmpfs of a given size mounted on a directory (needs the right to mount)."""

    def __init__(self, where: Path, size_bytes: int):
        self.where = Path(where)
        self.where.mkdir(parents=True, exist_ok=True)
        _mount(["-t", "tmpfs", "-o", f"size={int(size_bytes)}", "tmpfs", str(self.where)])

    def grow(self) -> None:
        """Free the disk: the restart has room."""
        _mount(["-o", f"remount,size={ROOMY}", str(self.where)])

    def unmount_keeping(self) -> None:
        """Unmount, keeping the contents in the same directory (copied to the real disk)."""
        kept = self.where.with_name(self.where.name + ".kept")
        shutil.copytree(self.where, kept, symlinks=True)
        subprocess.run(["umount", str(self.where)], check=True, capture_output=True)
        self.where.rmdir()
        os.replace(kept, self.where)


def can_mount(probe: Path) -> bool:
    """True if a tmpfs can be mounted here (root, or a container that allows it)."""
    try:
        t = Tmpfs(probe, 1 << 20)
    except (OSError, subprocess.CalledProcessError):
        shutil.rmtree(probe, ignore_errors=True)
        return False
    subprocess.run(["umount", str(t.where)], check=True, capture_output=True)
    t.where.rmdir()
    return True


def _mount(args: list[str]) -> None:
    subprocess.run(["mount", *args], check=True, capture_output=True)


def disk_bytes(path: Path) -> int:
    """Bytes the files under ``path`` occupy (allocated blocks, as a tmpfs counts them)."""
    total = 0
    for root, _, files in os.walk(path):
        for f in files:
            try:
                total += os.lstat(os.path.join(root, f)).st_blocks * 512
            except OSError:
                pass
    return total
