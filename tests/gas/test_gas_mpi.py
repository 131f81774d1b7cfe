"""sandFoam on 2 MPI ranks against 1: the decomposition into whole columns, a standalone and a
driven coupled run agreeing to the linear solvers' tolerance, the mesh record bit for bit, a
dead rank, and a restart on another gas rank count.

Agreement. A parallel linear solve is not the serial one (the preconditioners and GAMG's
agglomeration work per processor), so the two runs' iterates differ by what each solver leaves
of its residual. With relTol 0 and an absolute tolerance TOL on p and U, the measured
difference of U after each step is a few TOL (4e-10 m/s for TOL = 1e-10 over 10 steps, 1e-12
for 1e-12: it follows the tolerance down, so it is the solver's, not the exchange's); the tests
allow 100 TOL. With the default relTol (0.01 on the first pressure corrector) the same runs
differ by ~1e-4 m/s, the first corrector's unconverged part.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from orchestrator.errors import SetupError, SolverFailed
from orchestrator.gas import GasSolver, OpenFOAMProfile, SolverControls, case_options
from orchestrator.gas.decomposition import Decomposition, allowed_ranks, plan, processor_dirs
from orchestrator.gas.foamio import read_internal_field
from orchestrator.inputs.mesh import block_mesh
from orchestrator.scene import scene_from_dict

from ..conftest import case_dict, mini_quickstart
from .gas_scenes import gas_scene

TOL = 1e-10
"""absolute tolerance of p and U (relTol 0) in the comparisons"""
AGREE = 100 * TOL
TIGHT = SolverControls(p_tolerance=TOL, u_tolerance=TOL, p_rel_tolerance=0.0, u_rel_tolerance=0.0)


@pytest.fixture(scope="module")
def profile() -> OpenFOAMProfile:
    try:
        prof = OpenFOAMProfile.detect()
        for tool in ("blockMesh", "decomposePar", "reconstructPar"):
            prof.tool(tool)
    except SetupError as exc:
        pytest.fail(f"the gas solver is not usable: {exc}", pytrace=False)
    if shutil.which("mpirun") is None:
        pytest.fail("mpirun is not installed (run `make setup`: openmpi-bin); MPI tests must not be skipped")
    return prof


def bed_scene(**kw):
    """A 2D layer of air over a bed under the mixing length grown by the air (the closure that
    integrates up the columns)."""
    args = dict(cells_x=4, cells_y=30, length_x=0.02, height_y=0.05, turbulence="mixing-length", u_star=0.4,
                fluid_dt=1e-3, duration=1.0, output_interval=0.005)
    args.update(kw)
    return gas_scene(**args)


def three_d_scene(cells_z: int = 2):
    d = case_dict("quickstart")
    d["domain"].update(dimension="3d", depth_z_m=0.01, z_boundary="periodic")
    d["gas"]["mesh"]["cells_z"] = cells_z
    return scene_from_dict(d)


def read_labels(path: Path) -> np.ndarray:
    """An ASCII labelList (cellProcAddressing)."""
    text = path.read_text()
    m = re.search(r"^(\d+)\s*\(\s*(.*?)\)", text.split("}", 1)[1], re.S | re.M)
    values = np.array(m.group(2).split(), dtype=int)
    assert len(values) == int(m.group(1))
    return values


def proc_of_cells(case: Path, n_cells: int) -> np.ndarray:
    owner = np.full(n_cells, -1)
    for rank, proc in enumerate(processor_dirs(case)):
        cells = read_labels(proc / "constant" / "polyMesh" / "cellProcAddressing")
        assert (owner[cells] == -1).all(), "a cell on two processors"
        owner[cells] = rank
    assert (owner >= 0).all(), "a cell on no processor"
    return owner


# ----------------------------------------------------------------------------------------
# The decomposition
# ----------------------------------------------------------------------------------------


def test_plans_split_along_x_and_z_into_whole_columns():
    mesh2 = block_mesh(bed_scene(cells_x=6))
    assert allowed_ranks(mesh2) == [1, 2, 3, 6]
    assert plan(mesh2, 3) == Decomposition(3, 1)
    with pytest.raises(SetupError, match=r"--gas-ranks = 4: .*6 columns along x.*allowed: --gas-ranks in \{1, 2, 3, 6\}"):
        plan(mesh2, 4)
    with pytest.raises(SetupError, match=r"--gas-ranks = 0: must be a positive integer"):
        plan(mesh2, 0)
    mesh3 = block_mesh(three_d_scene(cells_z=2))
    assert plan(mesh3, 4) == Decomposition(2, 2)
    assert plan(mesh3, 2) == Decomposition(2, 1)  # the shorter cut (2 faces per row, not 6)


def test_launch_of_a_parallel_gas(monkeypatch):
    """sandFoam on M ranks: its own mpirun (or the gas launcher, which starts the M ranks);
    one rank: no MPI launcher at all."""
    from orchestrator.gas.tools import launch_command

    prof = OpenFOAMProfile(sandfoam=Path("sandFoam"), project_dir=Path("openfoam"), mpi_launcher=("mpirun",))
    monkeypatch.delenv("SANDSTORM_GAS_LAUNCHER", raising=False)
    assert launch_command(prof, 1, ["sandFoam", "-coupled"]) == ["sandFoam", "-coupled"]
    cmd = launch_command(prof, 2, ["sandFoam", "-coupled"])
    assert cmd[:3] == ["mpirun", "-np", "2"] and cmd[-3:] == ["sandFoam", "-coupled", "-parallel"]
    monkeypatch.setenv("SANDSTORM_GAS_LAUNCHER", "srun --exact --mpi=pmix -n 2")
    assert launch_command(prof, 2, ["sandFoam"]) == ["srun", "--exact", "--mpi=pmix", "-n", "2", "sandFoam",
                                                     "-parallel"]


@pytest.mark.solver
def test_decomposed_case_holds_whole_columns(tmp_path, profile):
    """decomposePar's blocks, read back from cellProcAddressing: every column (one x-z position,
    all rows) on one processor, and the blocks the plan says."""
    scene = three_d_scene(cells_z=2)
    g = GasSolver(scene, profile, ranks=4)
    case = g.write_input(tmp_path)
    mesh = g.mesh
    owner = proc_of_cells(case, mesh.n_cells)
    columns = owner.reshape(mesh.nz, mesh.ny, mesh.nx)
    assert (columns == columns[:, :1, :]).all(), "a column spans two processors"
    np.testing.assert_array_equal(owner, Decomposition(2, 2).rank_of_cells(mesh))
    assert sorted(np.bincount(owner)) == [mesh.n_cells // 4] * 4
    assert (case / "log.decomposePar").is_file()


@pytest.mark.solver
def test_a_column_split_across_ranks_is_refused(tmp_path, profile):
    """sandFoam's own guard: a case cut along y stops with the column named."""
    scene = bed_scene()
    opts = case_options(scene, "standalone", delta_t=1e-3, end_time=2e-3, write_interval=1e-3)
    g = GasSolver(scene, profile, options=opts, ranks=2)
    case = g.write_input(tmp_path)
    text = (case / "system" / "decomposeParDict").read_text().replace("n               (2 1 1);",
                                                                     "n               (1 2 1);")
    (case / "system" / "decomposeParDict").write_text(text)
    g.run_tool("decomposePar", ["-force"])
    with pytest.raises(SolverFailed, match=r"sandFoam failed: exit code 1"):
        g.execute(tmp_path)
    log = (case / "log.sandFoam").read_text()
    assert "bedColumns: the column at x = " in log and "spans processors 0 and 1" in log


# ----------------------------------------------------------------------------------------
# Standalone
# ----------------------------------------------------------------------------------------


@pytest.mark.solver
def test_clear_air_on_two_ranks_matches_one(tmp_path, profile):
    scene = bed_scene()
    opts = case_options(scene, "standalone", delta_t=1e-3, end_time=0.02, write_interval=0.01, solver=TIGHT)
    u0 = (1.0, 0.0, 0.0)
    res = {}
    for ranks in (1, 2):
        run = tmp_path / f"r{ranks}"
        g = GasSolver(scene, profile, options=opts, fields={"U": u0}, ranks=ranks)
        g.write_input(run)
        g.execute(run)
        res[ranks] = g.read_results(run)
    one, two = res[1], res[2]
    assert one.times == two.times == (0.0, 0.01, 0.02)
    du = np.abs(one.U - two.U).max()
    dnu = np.abs(one.nu_eff - two.nu_eff).max() / np.abs(one.nu_eff).max()
    print(f"MEASURED standalone 1 vs 2 ranks after 20 steps: max |dU| = {du:.2e} m/s, max |dnuEff|/nuEff = {dnu:.2e}")
    assert du < AGREE
    assert dnu < 1e-6
    case2 = GasSolver.case_dir(tmp_path / "r2")
    assert "Reconstructing" in (case2 / "log.reconstructPar").read_text() or (case2 / "0.02" / "U").is_file()
    assert len(processor_dirs(case2)) == 2
    vtk = GasSolver(scene, profile, options=opts).export_vtk(tmp_path / "r2")
    assert (vtk / "gas.vtm.series").is_file() or any(vtk.iterdir())


# ----------------------------------------------------------------------------------------
# Coupled, driven from Python
# ----------------------------------------------------------------------------------------


def driven_fields(mesh_rec: np.ndarray):
    """alpha, Ksl and the explicit source of a particle layer, varying along x (so the cut
    between the ranks sees a non-uniform flow)."""
    x, y = mesh_rec[:, 0], mesh_rec[:, 1]
    layer = y < 0.01
    alpha = np.where(layer, 0.6 + 0.1 * np.sin(300 * x), 1.0)
    ksl = np.where(layer, 20.0, 0.0)
    src = np.zeros((len(y), 3))
    src[layer, 0] = ksl[layer] * 0.2
    src[layer, 1] = 0.01 * np.cos(300 * x[layer])
    return alpha, ksl, src


def coupled_solver(profile, run: Path, ranks: int, timeout_s: float = 20.0) -> GasSolver:
    scene = bed_scene()
    opts = case_options(scene, "coupled", log_interval=10, solver=TIGHT)
    g = GasSolver(scene, profile, options=opts, fields={"U": (1.0, 0.0, 0.0)}, timeout_s=timeout_s, ranks=ranks)
    g.write_input(run)
    return g


@pytest.mark.solver
def test_coupled_steps_on_two_ranks_match_one(tmp_path, profile):
    steps = 10
    out = {}
    for ranks in (1, 2):
        run = tmp_path / f"r{ranks}"
        g = coupled_solver(profile, run, ranks)
        with g:
            first = g.execute(run)
            mesh_rec = g.read_mesh().data.copy()
            alpha, ksl, src = driven_fields(mesh_rec)
            states = [first] + [g.step(alpha, ksl, src) for _ in range(steps)]
            assert g.stop() == 0
        out[ranks] = (mesh_rec, states, g.read_results(run), g.case)
    (m1, s1, r1, _), (m2, s2, r2, case2) = out[1], out[2]
    assert np.array_equal(m1, m2), "the mesh record of 2 ranks is not the serial one"
    worst = 0.0
    for a, b in zip(s1, s2):
        assert a.step == b.step and a.time == b.time
        worst = max(worst, np.abs(a.U - b.U).max())
        np.testing.assert_allclose(b.nu_eff, a.nu_eff, rtol=1e-6)
    print(f"MEASURED coupled 1 vs 2 ranks over {steps} steps (tolerance {TOL:g}, relTol 0): max |dU| = {worst:.2e} m/s")
    assert 0 < worst < AGREE  # 0 would mean the two runs were one
    assert s2[-1].U[:, 0].min() < 0.95 * s2[-1].U[:, 0].max(), "the layer did not slow the air"
    # the stop path leaves a reconstructed last time, the one the exchange sent
    assert r1.time == r2.time == pytest.approx(steps * 1e-3)
    np.testing.assert_array_equal(r2.U, s2[-1].U)
    assert (case2 / "log.reconstructPar").is_file() and (case2 / "timings.sandFoam.json").is_file()
    assert "on 2 rank(s)" in (case2 / "log.sandFoam").read_text()


def _rank_pids(mpirun_pid: int) -> dict[int, int]:
    """{MPI rank: pid} of the sandFoam processes below mpirun."""
    out = {}
    for line in subprocess.run(["pgrep", "-P", str(mpirun_pid)], capture_output=True, text=True).stdout.split():
        pid = int(line)
        try:
            env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
        except OSError:
            continue
        for item in env:
            if item.startswith(b"OMPI_COMM_WORLD_RANK="):
                out[int(item.split(b"=", 1)[1])] = pid
    return out


def _left_behind(case: Path) -> str:
    return subprocess.run(["pgrep", "-af", f"sandFoam.*{case}"], capture_output=True, text=True).stdout.strip()


@pytest.mark.solver
@pytest.mark.parametrize("victim", [0, 1])
def test_killing_one_gas_rank_fails_clearly_and_leaves_no_process(tmp_path, profile, victim):
    g = coupled_solver(profile, tmp_path, 2)
    with g:
        g.execute(tmp_path)
        alpha, ksl, src = driven_fields(g.read_mesh().data)
        g.step(alpha, ksl, src)
        ranks = _rank_pids(g.proc.pid)
        assert sorted(ranks) == [0, 1]
        os.kill(ranks[victim], signal.SIGKILL)
        t0 = time.perf_counter()
        with pytest.raises(SolverFailed) as info:
            for _ in range(50):
                g.step(alpha, ksl, src)
        msg = str(info.value)
        assert msg.startswith("sandFoam failed: sandFoam exited"), msg
        assert "log.sandFoam" in msg and "-parallel" in msg
        assert time.perf_counter() - t0 < 15, "the dead rank was noticed only after a time-out"
    deadline = time.time() + 10
    while _left_behind(tmp_path) and time.time() < deadline:
        time.sleep(0.2)
    assert _left_behind(tmp_path) == ""


@pytest.mark.solver
def test_processor_field_is_the_exchange_order(tmp_path, profile):
    """The field a processor writes holds, cell by cell through cellProcAddressing, the very
    numbers the master sent in the global order: alpha of the last step, exactly."""
    g = coupled_solver(profile, tmp_path, 2)
    with g:
        g.execute(tmp_path)
        alpha, ksl, src = driven_fields(g.read_mesh().data)
        for _ in range(5):
            g.step(alpha, ksl, src)
        g.stop()
    case = g.case
    n = g.n_cells
    for proc in processor_dirs(case):
        cells = read_labels(proc / "constant" / "polyMesh" / "cellProcAddressing")
        local = read_internal_field(proc / "0.005" / "alpha", len(cells))
        np.testing.assert_array_equal(local, alpha[cells])
    np.testing.assert_array_equal(read_internal_field(case / "0.005" / "alpha", n), alpha)


# ----------------------------------------------------------------------------------------
# Restart on another gas rank count
# ----------------------------------------------------------------------------------------

END_S, BREAK_S = 0.008, 0.004


def restart_scene(duration_s: float):
    """The restart tests' small quickstart (2 columns of gas cells: one per rank), checkpointed
    every 0.002 s."""
    return scene_from_dict(mini_quickstart("gas-ranks-restart", duration_s, contacts=False,
                                           checkpoint_interval_s=0.002))


def tight_gas(scene, ranks: int, start_time: str = "0") -> GasSolver:
    return GasSolver(scene, options=case_options(scene, start_time=start_time, solver=TIGHT), ranks=ranks)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, profile):
    from orchestrator.run.coupled import run_coupled

    run = tmp_path_factory.mktemp("gas-restart") / "whole"
    run.mkdir()
    sc = restart_scene(END_S)
    run_coupled(sc, run, "reference", gas=tight_gas(sc, 1))
    return run


@pytest.mark.solver
@pytest.mark.parametrize("before, after", [(2, 1), (1, 2)])
def test_restart_on_another_gas_rank_count(tmp_path, uninterrupted, before, after):
    """A run checkpointed on `before` gas ranks continues on `after`: the checkpoint names a
    serial time directory, the restart decomposes it again (or runs it serially), and the
    continued run ends where the uninterrupted serial one does, to the solver tolerance's
    consequences (the reference DEM is deterministic, but its colliding grains amplify the gas's
    difference)."""
    from orchestrator.rundir import checkpoint
    from orchestrator.run.coupled import run_coupled
    from orchestrator.output.particles import iter_particles

    run = tmp_path / "broken"
    run.mkdir()
    first = restart_scene(BREAK_S)
    run_coupled(first, run, "reference", gas=tight_gas(first, before))
    _, info = checkpoint.latest(run)
    assert info.gas_time == "0.004" and (run / "gas" / "0.004" / "U").is_file()
    assert len(processor_dirs(run / "gas")) == (before if before > 1 else 0)
    sc = restart_scene(END_S)
    run_coupled(sc, run, "reference", restart=True, gas=tight_gas(sc, after, start_time=info.gas_time))
    gas = run / "gas"
    assert len(processor_dirs(gas)) == (after if after > 1 else 0)
    for t in ("0.002", "0.004", "0.006", "0.008"):
        assert (gas / t / "U").is_file(), t
    n = GasSolver(sc).n_cells
    u_ref = read_internal_field(uninterrupted / "gas" / "0.008" / "U", n)
    u = read_internal_field(gas / "0.008" / "U", n)
    du = np.abs(u - u_ref).max() / np.abs(u_ref).max()
    last = {f.step: f for f in iter_particles(run)}
    ref = {f.step: f for f in iter_particles(uninterrupted)}
    step = max(ref)
    assert step in last and np.array_equal(last[step].id, ref[step].id)
    dx = np.abs(last[step].position_m - ref[step].position_m).max()
    print(f"MEASURED restart {before} -> {after} gas ranks vs uninterrupted serial: max |dU|/max|U| = {du:.2e},"
          f" max |dx| = {dx:.2e} m")
    # a restart that lost the gas's state would be off by O(1); the solver-level difference of
    # the segment on 2 ranks (~1e-10 m/s) is amplified by the grains' collisions (measured:
    # dU/U 3.6e-6, dx 2.8e-3 d for 2 -> 1)
    assert du < 1e-4
    assert dx < 2e-2 * 3.3e-4
