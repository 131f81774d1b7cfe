"""Rank counts without running anything: the checks, the deck's processor grid, the SLURM script, the CLI."""

from __future__ import annotations

import copy
import shlex
import subprocess
import sys

import pytest

from orchestrator.run.cluster import slurm_script
from orchestrator.dem.liggghts.deck import render_deck
from orchestrator.errors import SandstormError
from orchestrator.run.ranks import Ranks, max_dem_ranks, rank_findings
from orchestrator.scene import scene_from_dict

from ..conftest import CASES, ROOT, case_dict

QUICKSTART = case_dict("quickstart")


def _codes(findings, level=None):
    return sorted(f.code for f in findings if level is None or f.level == level)


def three_d() -> dict:
    d = copy.deepcopy(QUICKSTART)
    d["domain"].update(dimension="3d", depth_z_m=0.01, z_boundary="periodic")
    return d


def test_processor_grid_never_splits_y():
    assert "processors      * 1 1\n" in render_deck(scene_from_dict(QUICKSTART))
    assert "processors      * 1 *\n" in render_deck(scene_from_dict(three_d()))


def test_max_ranks_follow_the_slabs_of_the_box():
    d = 3.3e-4 * 1.5
    assert max_dem_ranks(scene_from_dict(QUICKSTART)) == int(0.03 // d) == 60
    assert max_dem_ranks(scene_from_dict(three_d())) == 60 * int(0.01 // d)


def test_rank_findings():
    scene = scene_from_dict(QUICKSTART)  # 1,732 particles, 240 cells
    assert rank_findings(scene, Ranks(), cores=1) == []
    assert _codes(rank_findings(scene, Ranks(dem=2), cores=8)) == ["particles-per-rank"]
    f = rank_findings(scene, Ranks(dem=1, gas=2), cores=8)  # 3 whole columns of 40 cells per rank
    assert _codes(f, "error") == []
    assert _codes(f, "warning") == ["cells-per-rank"]
    bad = rank_findings(scene, Ranks(dem=1, gas=4), cores=8)
    assert _codes(bad, "error") == ["gas-ranks"]
    assert ("--gas-ranks = 4: the gas mesh (6 columns along x, cut along x and z only, never y) does not split"
            " into 4 equal blocks of whole columns; allowed: --gas-ranks in {1, 2, 3, 6}") in bad[0].message
    more = rank_findings(scene, Ranks(dem=1, gas=2), cores=2)
    assert "1 DEM + 2 gas ranks on 2 cores" in next(x.message for x in more if x.code == "ranks-cores")
    cores = rank_findings(scene, Ranks(dem=4), cores=2)
    msg = next(x.message for x in cores if x.code == "ranks-cores")
    assert "4 DEM + 1 gas ranks on 2 cores" in msg and "--dem-ranks <= 1" in msg
    big = rank_findings(scene, Ranks(dem=61), cores=64)
    assert _codes(big, "error") == ["dem-ranks"]
    assert "allowed: --dem-ranks <= 60" in big[0].message


@pytest.mark.parametrize("bad", [0, -1])
def test_rank_counts_must_be_positive(bad):
    with pytest.raises(SandstormError, match=rf"--dem-ranks = {bad}: must be a positive integer"):
        Ranks(dem=bad)
    with pytest.raises(SandstormError, match=rf"--gas-ranks = {bad}: must be a positive integer"):
        Ranks(gas=bad)


def test_slurm_script_of_a_coupled_case(tmp_path):
    scene = scene_from_dict(QUICKSTART)
    text = slurm_script(scene, CASES / "quickstart", tmp_path / "run", "liggghts", Ranks(dem=4))
    lines = text.splitlines()
    assert lines[0] == "#!/bin/bash"
    assert "#SBATCH --nodes=1" in lines and "#SBATCH --ntasks=6" in lines  # 4 DEM + 1 gas + the coupler
    env = dict(shlex.split(line[len("export "):])[0].split("=", 1) for line in lines if line.startswith("export "))
    assert env["SANDSTORM_EXCHANGE_ROOT"] == "run"
    assert shlex.split(env["SANDSTORM_MPI_LAUNCHER"])[:2] == ["srun", "--exact"]
    assert shlex.split(env["SANDSTORM_GAS_LAUNCHER"]) == ["srun", "--exact", "-n", "1"]
    run = shlex.split(lines[-1])
    assert run[:3] == ["sandstorm", "run", str(CASES / "quickstart")]
    assert run[run.index("--dem-ranks") + 1] == "4" and run[run.index("--gas-ranks") + 1] == "1"
    assert run[run.index("--out") + 1] == str(tmp_path / "run")
    script = tmp_path / "job.slurm"
    script.write_text(text)
    assert subprocess.run(["bash", "-n", str(script)]).returncode == 0


def test_slurm_script_of_a_parallel_gas(tmp_path):
    scene = scene_from_dict(QUICKSTART)
    text = slurm_script(scene, CASES / "quickstart", tmp_path / "run", "liggghts", Ranks(dem=2, gas=2))
    lines = text.splitlines()
    assert "#SBATCH --ntasks=5" in lines  # 2 DEM + 2 gas + the coupler
    env = dict(shlex.split(line[len("export "):])[0].split("=", 1) for line in lines if line.startswith("export "))
    assert shlex.split(env["SANDSTORM_GAS_LAUNCHER"]) == ["srun", "--exact", "--mpi=pmix", "-n", "2"]
    run = shlex.split(lines[-1])
    assert run[run.index("--gas-ranks") + 1] == "2"


def test_slurm_script_of_a_dry_case(tmp_path):
    scene = scene_from_dict(case_dict("settling"))
    text = slurm_script(scene, CASES / "settling", tmp_path / "run", "liggghts", Ranks(dem=2))
    assert "#SBATCH --ntasks=2" in text.splitlines()
    assert "SANDSTORM_GAS_LAUNCHER" not in text


def test_cli_render_slurm_and_check(tmp_path):
    out = tmp_path / "run"
    cli = [sys.executable, "-m", "orchestrator.cli"]
    r = subprocess.run([*cli, "render", str(CASES / "quickstart"), str(out), "--dem-ranks", "2", "--slurm"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "--dem-ranks 2" in (out / "job.slurm").read_text()
    assert '"dem_ranks": 2' in (out / "run.json").read_text()
    r = subprocess.run([*cli, "check", str(CASES / "quickstart"), "--gas-ranks", "2"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "[gas-ranks]" not in r.stdout and "[cells-per-rank]" in r.stdout
    r = subprocess.run([*cli, "check", str(CASES / "quickstart"), "--gas-ranks", "4"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode == 2
    assert "[gas-ranks] --gas-ranks = 4: the gas mesh (6 columns along x" in r.stdout
    assert "allowed: --gas-ranks in {1, 2, 3, 6}" in r.stdout
    r = subprocess.run([*cli, "check", str(CASES / "quickstart"), "--gas-ranks", "0"], capture_output=True,
                       text=True, cwd=ROOT)
    assert r.returncode != 0 and "--gas-ranks = 0: must be a positive integer" in r.stdout + r.stderr
    out2 = tmp_path / "run2"
    r = subprocess.run([*cli, "render", str(CASES / "quickstart"), str(out2), "--gas-ranks", "2", "--slurm"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "n               (2 1 1);" in (out2 / "gas" / "system" / "decomposeParDict").read_text()
    assert '"gas_ranks": 2' in (out2 / "run.json").read_text()
