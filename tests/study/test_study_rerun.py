"""A study run again into its directory runs its points again (each point's run is replaced on
purpose), keeps them with --reuse, and refuses a study directory another study is using.

A dry study of 40 grains with the reference DEM: two points of a few seconds each.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.errors import RunDirBusy
from orchestrator.rundir.lock import RunLock
from orchestrator.scene.tomlfile import to_toml

from ..conftest import case_dict

STUDY = """
base = "base.toml"
name = "rerun"
jobs = 1
dem = "reference"
[statistics]
replicates = 10
[[knobs]]
name = "dt_fraction"
values = [0.05, 0.07]
reference = 0.05
"""


def write_study(tmp_path: Path) -> Path:
    data = copy.deepcopy(case_dict("settling"))
    data["name"] = "rerun-base"
    data["domain"].update(length_x_m=0.005, height_y_m=0.01)
    data["particles"].update(count=40, fill_y_min_m=0.001, fill_y_max_m=0.009)
    data["time"].update(dem_dt_s=1e-6, duration_s=0.02)
    data["output"].update(particles_interval_s=0.005, contacts=False)
    (tmp_path / "base.toml").write_text(to_toml(data))
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    return path


def study(tmp_path: Path, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", "study", *map(str, args)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)


def results(out: Path) -> dict:
    return {p.name: json.loads((p / "result.json").read_text()) for p in out.iterdir() if (p / "result.json").is_file()}


@pytest.mark.slow  # 50-100 s on the loaded 2-core machine: the heaviest pure-Python test
def test_a_study_runs_its_points_again_or_reuses_them(tmp_path):
    path = write_study(tmp_path)
    out = tmp_path / "out"
    first = study(tmp_path, path, "--out", out)
    assert first.returncode == 0, first.stdout + first.stderr
    ran = results(out)
    assert set(ran) == {"reference", "dt_fraction-0.07"} and all(r["status"] == "ok" for r in ran.values())
    summaries = {p: (out / p / "run" / "summary.json").stat().st_mtime_ns for p in ran}
    again = study(tmp_path, path, "--out", out)
    assert again.returncode == 0, again.stdout + again.stderr
    assert all(r["status"] == "ok" for r in results(out).values()), results(out)
    assert all((out / p / "run" / "summary.json").stat().st_mtime_ns > t for p, t in summaries.items())
    kept = study(tmp_path, path, "--out", out, "--reuse")
    assert kept.returncode == 0 and kept.stdout.count(": reused (") == 2, kept.stdout


def test_a_study_directory_in_use_is_refused(tmp_path):
    path = write_study(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    with RunLock(out, "sandstorm study"):
        busy = study(tmp_path, path, "--out", out)
    assert busy.returncode == RunDirBusy.exit_code
    lines = busy.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {out} is in use by pid ") and "sandstorm study" in lines[0]
    assert sorted(p.name for p in out.iterdir()) == [], "nothing was written"
