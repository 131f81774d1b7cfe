"""A solver killed mid-run (kill -9), or Ctrl-C to the coupler: everything stops within 10 s.

Each test runs ``python -m orchestrator.cli run`` on a long coupled scene in a subprocess,
waits for the run's ``pids.json`` (the coupler writes it once both solvers are up: pids of
the coupler, sandFoam and the DEM process), lets the run advance, then signals one process
and checks: the coupler exits within 10 s; its message names the solver and quotes the
last lines of that solver's log; no solver process is left (``/proc/<pid>``); the outputs
written so far are readable (transport.csv, every VTK snapshot, failure.txt); a snapshot the
solver was still writing is moved to post/incomplete/ and named in failure.txt.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator.output.particles import iter_particles
from orchestrator.runtime.process import pid_alive as alive
from orchestrator.scene.tomlfile import to_toml

from ..conftest import as_foreground
from .scenes import bed

pytestmark = pytest.mark.solver

ROOT = Path(__file__).resolve().parents[2]
STOP_WITHIN_S = 10.0


def processes_mentioning(text: str) -> list[int]:
    """Pids whose command line contains ``text`` (e.g. the run directory)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmd and int(d.name) != os.getpid() and alive(int(d.name)):
            out.append(int(d.name))
    return out


def start_run(tmp_path: Path, dem: str = "liggghts"):
    data = bed("robust", duration=2.0)  # 100,000 fluid steps: it is always stopped early
    data["output"] = {"particles_interval_s": 2e-4, "thermo_interval_s": 1e-4}
    scene = tmp_path / "scene.toml"
    scene.write_text(to_toml(data))
    run_dir = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "run", str(scene), "--out", str(run_dir), "--dem", dem,
         "--no-progress"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
        preexec_fn=as_foreground,
    )
    pids_file = run_dir / "pids.json"
    deadline = time.monotonic() + 120
    while not pids_file.exists():
        if proc.poll() is not None:
            raise AssertionError(f"the run ended before it started: {proc.communicate()}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError("no pids.json within 120 s")
        time.sleep(0.05)
    pids = json.loads(pids_file.read_text())
    assert pids["coupler"] == proc.pid
    # let it advance past a few snapshots (the newest may still be being written when we kill)
    post = run_dir / "post"
    while len(list(post.glob("particles_*.vtp"))) < 5:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no snapshots within 120 s"
        time.sleep(0.05)
    return proc, run_dir, pids


def wait_exit(proc) -> tuple[float, str, str]:
    t0 = time.monotonic()
    try:
        out, err = proc.communicate(timeout=STOP_WITHIN_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"the coupler did not stop within {STOP_WITHIN_S} s:\n{err[-3000:]}")
    return time.monotonic() - t0, out, err


def assert_clean(run_dir: Path, pids: dict) -> None:
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline and any(alive(p) for p in (pids["sandFoam"], pids["dem"]) if p):
        time.sleep(0.05)
    left = [name for name in ("sandFoam", "dem", "coupler") if pids[name] and alive(pids[name])]
    assert not left, f"processes left behind: {left}"
    assert not processes_mentioning(str(run_dir)), "a process still names the run directory"
    assert not (run_dir / "pids.json").exists()
    rows = np.loadtxt(run_dir / "transport.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[0] >= 2 and rows.shape[1] == 2 and np.isfinite(rows).all()
    frames = list(iter_particles(run_dir))
    assert len(frames) >= 3 and all(f.count == 150 for f in frames)
    failure = (run_dir / "failure.txt").read_text()
    assert failure.startswith("stopped at fluid step ")
    aside = sorted((run_dir / "post" / "incomplete").glob("*")) if (run_dir / "post" / "incomplete").is_dir() else []
    print(f"MEASURED: {len(aside)} snapshot(s) set aside as incomplete")
    for path in aside:  # a snapshot the solver was writing when it died is out of the series and named
        assert f"post/incomplete/{path.name}" in failure


def test_liggghts_worker_killed(tmp_path, liggghts_binary):
    proc, run_dir, pids = start_run(tmp_path)
    # what a kill during a write leaves (too rare to provoke on purpose): a truncated snapshot
    cut = run_dir / "post" / "particles_100.vtp"
    cut.write_bytes(cut.read_bytes()[:20000])
    os.kill(pids["dem"], signal.SIGKILL)
    took, out, err = wait_exit(proc)
    print(f"MEASURED: coupler stopped {took:.2f} s after kill -9 of the LIGGGHTS worker")
    assert proc.returncode == 4, err
    assert "LIGGGHTS failed: the LIGGGHTS worker" in err and "was killed by signal 9 (SIGKILL)" in err
    assert "last lines of log.liggghts:" in err
    assert "set aside" in err and "post/incomplete/particles_100.vtp" in err
    assert (run_dir / "post" / "incomplete" / "particles_100.vtp").stat().st_size == 20000
    assert_clean(run_dir, pids)


def test_sandfoam_killed(tmp_path, liggghts_binary):
    proc, run_dir, pids = start_run(tmp_path)
    os.kill(pids["sandFoam"], signal.SIGKILL)
    took, out, err = wait_exit(proc)
    print(f"MEASURED: coupler stopped {took:.2f} s after kill -9 of sandFoam")
    assert proc.returncode == 4, err
    assert "sandFoam failed: sandFoam exited (code -9)" in err
    assert "last lines of log.sandFoam:" in err
    assert_clean(run_dir, pids)


def test_ctrl_c_stops_everything(tmp_path, liggghts_binary):
    proc, run_dir, pids = start_run(tmp_path)
    os.kill(proc.pid, signal.SIGINT)
    took, out, err = wait_exit(proc)
    print(f"MEASURED: coupler stopped {took:.2f} s after SIGINT")
    assert proc.returncode == 130, err  # 128 + SIGINT
    assert "Traceback" not in err
    assert_clean(run_dir, pids)
    assert "interrupted (Ctrl-C)" in (run_dir / "failure.txt").read_text()


def test_reference_dem_run_killed_gas(tmp_path):
    """The in-process reference DEM: pids.json has no DEM pid; sandFoam's death still stops the run."""
    proc, run_dir, pids = start_run(tmp_path, dem="reference")
    assert pids["dem"] is None and pids["dem_solver"] == "reference"
    os.kill(pids["sandFoam"], signal.SIGKILL)
    took, out, err = wait_exit(proc)
    assert proc.returncode == 4 and "sandFoam failed" in err
    assert_clean(run_dir, pids)


def test_coupler_killed_solvers_exit_by_themselves(tmp_path, liggghts_binary):
    """kill -9 of the coupler: sandFoam and the worker watch its pid and exit."""
    proc, run_dir, pids = start_run(tmp_path)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=5)
    t0 = time.monotonic()
    while any(alive(pids[n]) for n in ("sandFoam", "dem")) and time.monotonic() - t0 < STOP_WITHIN_S:
        time.sleep(0.05)
    took = time.monotonic() - t0
    print(f"MEASURED: solvers exited {took:.2f} s after kill -9 of the coupler")
    left = [n for n in ("sandFoam", "dem") if alive(pids[n])]
    for n in left:
        os.kill(pids[n], signal.SIGKILL)
    assert not left, f"still running {STOP_WITHIN_S} s after the coupler died: {left}"


def children(pid: int) -> list[int]:
    """Direct child processes of ``pid`` (from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(d.name))
    return out


def test_dry_liggghts_killed(tmp_path, liggghts_binary):
    """A gas-free run: LIGGGHTS killed mid-run fails with its log, and a truncated snapshot is set aside."""
    data = bed("dry", duration=2.0)
    for key in ("gas", "coupling"):
        data.pop(key)
    scene = tmp_path / "scene.toml"
    scene.write_text(to_toml(data))
    run_dir = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "orchestrator.cli", "run", str(scene), "--out", str(run_dir), "--no-progress"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)), preexec_fn=as_foreground,
    )
    deadline = time.monotonic() + 120
    while len(list((run_dir / "post").glob("particles_*.vtp"))) < 4:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no snapshots within 120 s"
        time.sleep(0.05)
    solver = children(proc.pid)
    assert len(solver) == 1, solver
    cut = run_dir / "post" / "particles_100.vtp"
    cut.write_bytes(cut.read_bytes()[:20000])
    os.kill(solver[0], signal.SIGKILL)
    took, out, err = wait_exit(proc)
    print(f"MEASURED: the run stopped {took:.2f} s after kill -9 of LIGGGHTS")
    assert proc.returncode == 4, err
    assert "LIGGGHTS failed: LIGGGHTS was killed by signal 9 (SIGKILL)" in err
    # the log reaches its last thermo line (step, 150 atoms, ...): LIGGGHTS runs line-buffered
    assert "last lines of log.liggghts:" in err and re.search(r"^\s+\d+\s+150\s", err, re.MULTILINE), err
    assert "post/incomplete/particles_100.vtp" in err
    assert not alive(solver[0])
    frames = list(iter_particles(run_dir))
    assert len(frames) >= 2 and all(f.count == 150 for f in frames)
