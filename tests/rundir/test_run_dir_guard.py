"""Guarded run directories: one run at a time in a directory, and no earlier run overwritten
unless asked (``--overwrite``) or continued (``--restart``).

Every run here is a real ``sandstorm run`` process with the reference DEM on a small dry scene.
The double start holds the first run still (SIGSTOP) once it owns the lock, so the second one
meets a live owner whatever the machine's speed, then lets it finish.
"""

from __future__ import annotations

import copy
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.errors import RunDirBusy
from orchestrator.rundir.layout import RunDir
from orchestrator.rundir.lock import LOCK_FILE, RunLock, read_owner
from orchestrator.scene.tomlfile import to_toml

from ..conftest import as_foreground, case_dict

ROOT = Path(__file__).resolve().parents[2]


def small_scene(tmp_path: Path, duration_s: float = 0.02) -> Path:
    """40 grains falling for ``duration_s`` (about a second of wall time per 0.02 s)."""
    data = copy.deepcopy(case_dict("settling"))
    data["name"] = "guard"
    data["domain"].update(length_x_m=0.005, height_y_m=0.01)
    data["particles"].update(count=40, fill_y_min_m=0.001, fill_y_max_m=0.009)
    data["time"].update(dem_dt_s=1e-6, duration_s=duration_s)
    data["output"].update(particles_interval_s=0.005, contacts=False)
    path = tmp_path / "scene.toml"
    path.write_text(to_toml(data))
    return path


def sandstorm(*args) -> list[str]:
    return [sys.executable, "-m", "orchestrator.cli", *map(str, args)]


def run(cwd: Path, *args) -> subprocess.CompletedProcess:
    return subprocess.run(sandstorm(*args), cwd=cwd, capture_output=True, text=True, timeout=300,
                          env=dict(os.environ, PYTHONPATH=str(ROOT)))


def listing(d: Path) -> dict:
    """Every file under ``d`` but the lock, with its size and modification time."""
    return {str(p.relative_to(d)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(d.rglob("*")) if p.is_file() and p.name != LOCK_FILE}


def wait_for_owner(lock: Path, proc: subprocess.Popen, deadline_s: float = 120.0) -> None:
    deadline = time.monotonic() + deadline_s
    while True:
        owner = read_owner(lock)
        if owner is not None and owner.pid == proc.pid:
            return
        assert proc.poll() is None, f"the run ended before it locked its directory: {proc.communicate()}"
        assert time.monotonic() < deadline, "no lock within the deadline"
        time.sleep(0.005)


def test_second_run_into_a_running_directory_is_refused(tmp_path):
    scene = small_scene(tmp_path, duration_s=0.1)
    run_dir = tmp_path / "run"
    first = subprocess.Popen(sandstorm("run", scene, "--out", run_dir, "--dem", "reference", "--no-progress"),
                             cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=dict(os.environ, PYTHONPATH=str(ROOT)), preexec_fn=as_foreground)
    try:
        wait_for_owner(run_dir / LOCK_FILE, first)
        os.kill(first.pid, signal.SIGSTOP)
        try:
            assert read_owner(run_dir / LOCK_FILE).pid == first.pid, "the first run ended before it was held"
            before = listing(run_dir)
            second = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress")
            overwrite = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress",
                            "--overwrite")
            assert listing(run_dir) == before, "a refused run touched the directory"
        finally:
            os.kill(first.pid, signal.SIGCONT)
        out, err = first.communicate(timeout=300)
    finally:
        if first.poll() is None:
            first.kill()
    for refused in (second, overwrite):  # --overwrite does not break a live lock either
        assert refused.returncode == RunDirBusy.exit_code, refused.stderr
        assert "Traceback" not in refused.stderr and refused.stdout == ""
        lines = refused.stderr.strip().splitlines()
        assert len(lines) == 1, lines
        assert lines[0].startswith(f"error: {run_dir.resolve()} is in use by pid {first.pid} (sandstorm run, host ")
    assert first.returncode == 0, err
    summary = json.loads(RunDir(run_dir).summary_json.read_text())
    assert summary["particles_end"] == 40
    assert not (run_dir / LOCK_FILE).exists(), "the lock is released at the end"


def test_a_finished_run_is_kept_unless_overwrite(tmp_path):
    scene = small_scene(tmp_path)
    run_dir = tmp_path / "run"
    done = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress")
    assert done.returncode == 0, done.stderr
    before = listing(run_dir)
    again = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress")
    assert again.returncode == 2 and "Traceback" not in again.stderr
    lines = again.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"error: run directory {run_dir.resolve()} holds a finished run (summary.json):"
                               " give --overwrite to replace it")
    assert "--restart" in lines[0]
    assert listing(run_dir) == before and not (run_dir / LOCK_FILE).exists()
    both = run(tmp_path, "run", scene, "--out", run_dir, "--restart", "--overwrite")
    assert both.returncode == 2 and "--restart and --overwrite exclude each other" in both.stderr
    assert listing(run_dir) == before
    # a stray report of the old run goes with it; a file the run does not write stays
    (run_dir / "report").mkdir()
    (run_dir / "notes.txt").write_text("mine\n")
    replaced = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress", "--overwrite")
    assert replaced.returncode == 0, replaced.stderr
    after = listing(run_dir)
    assert after["summary.json"][1] > before["summary.json"][1]
    assert not (run_dir / "report").exists() and (run_dir / "notes.txt").read_text() == "mine\n"


def test_a_stopped_run_is_kept_too(tmp_path):
    """SIGTERM stops a run as Ctrl-C does: the lock goes, and the unfinished run is not overwritten."""
    scene = small_scene(tmp_path, duration_s=0.5)
    run_dir = tmp_path / "run"
    proc = subprocess.Popen(sandstorm("run", scene, "--out", run_dir, "--dem", "reference", "--no-progress"),
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    try:
        wait_for_owner(run_dir / LOCK_FILE, proc)
        deadline = time.monotonic() + 120
        while not RunDir(run_dir).log("reference").is_file():  # the run has begun writing
            assert proc.poll() is None and time.monotonic() < deadline, "the run did not start"
            time.sleep(0.005)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert not (run_dir / LOCK_FILE).exists()
    again = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress")
    assert again.returncode == 2
    assert f"run directory {run_dir.resolve()} holds a run that did not finish (log.reference, no summary.json)" \
        in again.stderr
    assert "give --overwrite to replace it" in again.stderr


def dead_pid() -> int:
    """The pid of a process that has ended and been reaped."""
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_stale_lock_is_taken_over(tmp_path):
    scene = small_scene(tmp_path)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    pid = dead_pid()
    (run_dir / LOCK_FILE).write_text(json.dumps({"pid": pid, "host": socket.gethostname(), "command": "sandstorm run",
                                                 "started": "2020-01-01 00:00:00"}) + "\n")
    done = run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress")
    assert done.returncode == 0, done.stderr
    assert f"taking over the stale lock of pid {pid} (sandstorm run, since 2020-01-01 00:00:00)" in done.stderr
    assert RunDir(run_dir).summary_json.is_file() and not (run_dir / LOCK_FILE).exists()


def test_a_lock_from_another_host_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / LOCK_FILE).write_text(json.dumps({"pid": 1, "host": "elsewhere", "command": "sandstorm run",
                                                 "started": "2020-01-01 00:00:00"}) + "\n")
    with pytest.raises(RunDirBusy, match=r"locked by pid 1 on host elsewhere .* remove .*run\.lock"):
        RunLock(run_dir).acquire()
    assert read_owner(run_dir / LOCK_FILE).host == "elsewhere", "the other host's lock is left as it was"


def test_lock_in_one_process(tmp_path):
    """A second lock on the same directory fails while the first is held; release removes the file."""
    with RunLock(tmp_path, "first") as first:
        assert first.held and read_owner(tmp_path / LOCK_FILE).pid == os.getpid()
        with pytest.raises(RunDirBusy, match=rf"is in use by pid {os.getpid()} \(first, host "):
            RunLock(tmp_path, "second").acquire()
    assert not (tmp_path / LOCK_FILE).exists()
    with RunLock(tmp_path, "third"):
        assert read_owner(tmp_path / LOCK_FILE).command == "third"


def test_render_respects_the_guard(tmp_path):
    scene = small_scene(tmp_path)
    run_dir = tmp_path / "run"
    assert run(tmp_path, "render", scene, run_dir, "--dem", "reference").returncode == 0
    # a rendered directory holds no run: it may be run, and rendered again
    assert RunDir(run_dir).previous_run() is None
    assert run(tmp_path, "run", scene, "--out", run_dir, "--dem", "reference", "--no-progress").returncode == 0
    again = run(tmp_path, "render", scene, run_dir, "--dem", "reference")
    assert again.returncode == 2 and "holds a finished run" in again.stderr
    assert run(tmp_path, "render", scene, run_dir, "--dem", "reference", "--overwrite").returncode == 0
    assert RunDir(run_dir).previous_run() is None


def test_a_full_disk_is_named(tmp_path, monkeypatch):
    import os
    from types import SimpleNamespace

    from orchestrator.rundir import layout

    assert layout.full_disk_note(tmp_path) == ""  # this disk has room
    monkeypatch.setattr(os, "statvfs", lambda p: SimpleNamespace(f_bavail=3, f_frsize=4096))
    note = layout.full_disk_note(tmp_path)
    assert note.startswith("No space left on device") and str(tmp_path) in note and "12288 bytes" in note
