"""Where a run's exchange records live: tmpfs when it can, the run directory otherwise."""

from __future__ import annotations

import os
import subprocess
import sys

from orchestrator.rundir.exchange_place import ROOT_ENV, place_for


def test_scratch_under_the_chosen_root_and_removed_on_release(tmp_path, monkeypatch):
    root = tmp_path / "mem"
    root.mkdir()
    monkeypatch.setenv(ROOT_ENV, str(root))
    place = place_for(tmp_path / "run-a")
    assert place.scratch is not None and place.scratch.parent == root / f"sandstorm-{os.getuid()}"
    assert place.scratch.name.startswith(f"{os.getpid()}-run-a-")
    assert place.gas.parent == place.scratch and place.dem.parent == place.scratch
    other = place_for(tmp_path / "elsewhere" / "run-a")
    assert other.scratch != place.scratch, "two runs of the same name must not share a directory"
    place.release()
    other.release()
    assert not place.scratch.exists() and not other.scratch.exists()


def test_a_dead_couplers_directory_is_removed_by_the_next_run(tmp_path, monkeypatch):
    root = tmp_path / "mem"
    root.mkdir()
    monkeypatch.setenv(ROOT_ENV, str(root))
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = root / f"sandstorm-{os.getuid()}" / f"{dead.pid}-old-run-0123abcd"
    (stale / "gas").mkdir(parents=True)
    (stale / "gas" / "to_gas.000000001.bin").write_bytes(b"x")
    live = root / f"sandstorm-{os.getuid()}" / f"{os.getpid()}-live-run-0123abcd"
    live.mkdir()
    place = place_for(tmp_path / "new-run")
    assert not stale.exists(), "the directory of a coupler that no longer lives stays behind"
    assert live.exists(), "the directory of a live coupler must not be touched"
    place.release()


def test_run_directory_when_asked_or_when_the_root_is_unusable(tmp_path, monkeypatch):
    run = tmp_path / "run"
    monkeypatch.setenv(ROOT_ENV, "run")
    place = place_for(run)
    assert place.scratch is None
    assert place.gas == (run / "gas" / "exchange").resolve() and place.dem == (run / "exchange-dem").resolve()
    monkeypatch.setenv(ROOT_ENV, str(tmp_path / "no-such-dir"))
    assert place_for(run).scratch is None
