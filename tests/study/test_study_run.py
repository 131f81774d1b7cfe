"""End to end: a tiny coupled sweep really runs LIGGGHTS and sandFoam, two points at once."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.runtime.process import pid_alive
from orchestrator.scene import load_scene

from ..conftest import as_foreground

pytestmark = pytest.mark.solver

ROOT = Path(__file__).resolve().parents[2]

TINY = """
base = "{base}"
name = "tiny"
jobs = 2
[overrides]
name = "tiny"
[overrides.domain]
length_x_m = 0.01
height_y_m = 0.04
[overrides.particles]
count = 250
fill_y_max_m = 0.006
[overrides.gas.mesh]
cells_x = 2
cells_y = 16
grading_y = 4.0
[overrides.time]
duration_s = 0.02
[overrides.output]
particles_interval_s = 0.002
thermo_interval_s = 0.001
[statistics]
start_s = 0.01
replicates = 100
[[knobs]]
name = "dem_steps_per_fluid_step"
values = [10, 5]
reference = 10
[[knobs]]
name = "window_s"
values = [0.01, 0.006]
reference = 0.01
[[knobs]]
name = "dt_fraction"
values = [0.15, 0.9]       # 0.9: refused by the pre-flight check, the sweep goes on
reference = 0.15
"""


def test_tiny_sweep(tmp_path, liggghts_binary):
    study = tmp_path / "study.toml"
    study.write_text(TINY.replace("{base}", str(ROOT / "cases" / "quickstart")))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "study", str(study), "--out", str(out)],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 4, proc.stdout + proc.stderr  # 4: one point failed, the others reported
    assert "Traceback" not in proc.stdout + proc.stderr
    for name in ("study.csv", "study.json", "pareto.png", "study.toml"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    rows = {r["setting"]: r for r in csv.DictReader(open(out / "study.csv"))}
    assert list(rows) == ["reference", "dem_steps_per_fluid_step=5", "window_s=0.006", "dt_fraction=0.9"]
    ref = rows["reference"]
    assert ref["status"] == "ok" and float(ref["speedup"]) == 1.0
    for q in ("Q_kg_m_s", "collision_stress_pa", "air_stress_bed_pa"):
        assert float(ref[f"{q}_error"]) == 0.0 and float(ref[f"{q}_sigma"]) > 0, q
        assert abs(float(rows["dem_steps_per_fluid_step=5"][f"{q}_error_sigma"])) > 0, q
    steps = rows["dem_steps_per_fluid_step=5"]
    assert steps["status"] == "ok" and float(steps["wall_s"]) > 0 and float(steps["cpu_s"]) > 0
    assert int(steps["dem_steps_per_fluid_step"]) == 5
    win = rows["window_s=0.006"]
    assert win["status"] == "analysed" and win["wall_estimated"] == "True"
    assert float(win["wall_s"]) == pytest.approx(float(ref["wall_s"]) * 0.016 / 0.02)
    bad = rows["dt_fraction=0.9"]
    assert bad["status"] == "failed"
    assert "dt-contact" in proc.stdout  # its log tail is printed
    assert "reference " in proc.stdout and "speed-up" in proc.stdout
    # each point is reproducible from its own scene file
    scene = load_scene(out / "dem_steps_per_fluid_step-5" / "scene.toml")
    assert scene.coupling.dem_steps_per_fluid_step == 5
    assert (out / "reference" / "run" / "summary.json").is_file()
    data = json.loads((out / "study.json").read_text())
    assert data["reference_window_s"] == pytest.approx([0.01, 0.02])
    # --table-only: nothing runs, the finished points' tables come back the same
    (out / "study.csv").unlink()
    walls = {p.name: (p / "result.json").stat().st_mtime for p in out.iterdir() if (p / "result.json").is_file()}
    again = subprocess.run([sys.executable, "-m", "orchestrator.cli", "study", str(study), "--out", str(out),
                            "--table-only"], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert again.returncode == 4, again.stdout + again.stderr  # the refused point has no run still
    assert "tables only: 2 of 3 runs finished earlier" in again.stdout
    assert {p.name: (p / "result.json").stat().st_mtime for p in out.iterdir()
            if (p / "result.json").is_file()} == walls
    rows2 = {r["setting"]: r for r in csv.DictReader(open(out / "study.csv"))}
    assert rows2["dem_steps_per_fluid_step=5"]["Q_kg_m_s"] == rows["dem_steps_per_fluid_step=5"]["Q_kg_m_s"]
    assert rows2["dt_fraction=0.9"]["status"] == "not run"


def test_ctrl_c_stops_every_point_and_solver(tmp_path, liggghts_binary):
    """SIGINT to the sweep: both running points and their solvers stop; no process outlives it."""
    study = tmp_path / "study.toml"
    study.write_text(TINY.replace("{base}", str(ROOT / "cases" / "quickstart"))
                     .replace("duration_s = 0.02", "duration_s = 0.5"))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator.cli", "study", str(study), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path,
                            preexec_fn=as_foreground)
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob("*/run/pids.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.3)
        pids_files = list(out.glob("*/run/pids.json"))
        assert len(pids_files) == 2, "both points should be running"
        pids = [p for f in pids_files for p in json.loads(f.read_text()).values() if isinstance(p, int)]
        proc.send_signal(signal.SIGINT)
        text, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, text
    assert "interrupted" in text and "Traceback" not in text
    time.sleep(0.5)
    assert [p for p in pids if pid_alive(p)] == []
    for f in pids_files:
        assert json.loads((f.parents[1] / "result.json").read_text())["status"] == "interrupted"
