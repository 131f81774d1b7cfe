"""Coupled mode: Python drives ONE persistent sandFoam process through the exchange files."""

from __future__ import annotations

import subprocess
import time

import numpy as np
import pytest

from .gas_scenes import gas_scene
from orchestrator.errors import SolverFailed
from orchestrator.gas import GasSolver, SolverControls, case_options

pytestmark = pytest.mark.solver

RHO, MU, TAU = 1.2, 1.785e-5, 0.012
DT = 1e-3
H, LX = 0.05, 0.02


def make_solver(profile, tmp_path, *, timeout_s=20.0, end=1.0, U0=(1.0, 0.0, 0.0)):
    s = gas_scene(
        cells_x=4, cells_y=40, length_x=LX, height_y=H, density=RHO, viscosity=MU, shear_stress=TAU,
        fluid_dt=DT, duration=end, output_interval=0.01,
    )
    # exactly-1D layers: PCG for p (see test_standalone)
    opts = case_options(s, "coupled", solver=SolverControls(p_solver="PCG"), log_interval=10)
    g = GasSolver(s, profile, options=opts, fields={"U": U0}, timeout_s=timeout_s)
    g.write_input(tmp_path)
    return s, g


def test_coupled_steps_momentum_budget_and_stop(tmp_path, profile):
    s, g = make_solver(profile, tmp_path)
    with g:
        state = g.execute(tmp_path)
        assert state.step == 0 and np.allclose(state.U[:, 0], 1.0)
        mesh = g.read_mesh().data
        np.testing.assert_allclose(mesh[:, :3], g.mesh.centres(), atol=1e-12)
        np.testing.assert_allclose(mesh[:, 3], g.mesh.volumes(), rtol=1e-10)
        V = mesh[:, 3]
        y = mesh[:, 1]
        layer = y < 0.0125
        alpha = np.where(layer, 0.6, 1.0)
        ksl = np.where(layer, 20.0, 0.0)  # 1/s
        up = 0.2  # particle velocity in the layer: explicit part of the drag Ksl*Up
        src = np.zeros((len(y), 3))
        src[layer, 0] = ksl[layer] * up
        area = LX * s.depth_m
        dy1 = g.mesh.y_edges[1] - g.mesh.y_edges[0]
        bottom = np.isclose(y, 0.5 * dy1)
        u_prev = state.U[:, 0].copy()
        worst = 0.0
        nsteps = 25
        for n in range(1, nsteps + 1):
            st = g.step(alpha, ksl, src)
            assert st.step == n and st.time == pytest.approx(n * DT)
            assert np.isfinite(st.U).all() and np.isfinite(st.nu_eff).all()
            u = st.U[:, 0]
            # x-momentum of the gas, per step: d/dt sum(alpha V U) = top stress - wall stress - drag + source
            dM = np.sum(alpha * V * (u - u_prev)) / DT
            # fixedShearStress sets the wall value from the previous interior value (explicit),
            # so the applied top flux is tau + nu (U_top^{n-1} - U_top^n) / (dy/2)
            top_cells = np.isclose(y, y.max())
            dyt = g.mesh.y_edges[-1] - g.mesh.y_edges[-2]
            lag = np.mean((MU / RHO) * (u_prev[top_cells] - u[top_cells]) / (0.5 * dyt))
            top = (TAU / RHO + lag) * area
            wall = np.sum(alpha[bottom] * (MU / RHO) * u[bottom] / (0.5 * dy1)) * area / bottom.sum()
            drag = np.sum(V * ksl * u) - np.sum(V * src[:, 0])
            resid = dM - (top - wall - drag)
            worst = max(worst, abs(resid) / abs(drag))
            # away from the wall and the layer edge the cells feel only the drag: implicit Euler
            mid = layer & (y > 0.006) & (y < 0.009)
            expect = (alpha[mid] * u_prev[mid] / DT + src[mid, 0]) / (alpha[mid] / DT + ksl[mid])
            np.testing.assert_allclose(u[mid], expect, rtol=1e-5)
            u_prev = u.copy()
        print(f"MEASURED coupled momentum budget: worst |residual|/|drag| = {worst:.2e} over {nsteps} steps")
        assert worst < 1e-4
        # the layer slowed down toward the particles, the clear gas above did not
        assert np.all(u_prev[layer & (y > 0.004)] < 0.95) and np.all(u_prev[y > 0.02] > 0.99)
        rc = g.stop()
    assert rc == 0
    case = tmp_path / "gas"
    final = case / f"{nsteps * DT:g}"
    assert (final / "U").is_file(), "the stop request must write the last time"
    log = (case / "log.sandFoam").read_text()
    assert "Stop requested by the coupler" in log and log.rstrip().endswith("End")
    res = g.read_results(tmp_path)
    assert res.time == pytest.approx(nsteps * DT)
    np.testing.assert_allclose(res.alpha, alpha)
    np.testing.assert_allclose(res.U[:, 0], u_prev, rtol=1e-9, atol=1e-12)


def wait_exit(proc, limit):
    t0 = time.monotonic()
    rc = proc.wait(timeout=limit)
    return rc, time.monotonic() - t0


def test_sandfoam_exits_when_the_coupler_dies(tmp_path, profile):
    peer = subprocess.Popen(["sleep", "600"])
    s, g = make_solver(profile, tmp_path, timeout_s=60.0)
    with g:
        g.execute(tmp_path, coupler_pid=peer.pid)
        for _ in range(3):
            g.step(1.0, 0.0)
        peer.kill()  # not reaped yet: a zombie must count as gone too
        rc, waited = wait_exit(g.proc, 30)
        peer.wait()
    assert rc != 0
    assert waited < 5.0, f"sandFoam took {waited:.1f} s to notice"
    log = (tmp_path / "gas" / "log.sandFoam").read_text()
    assert f"the coupler process (pid {peer.pid}) is gone" in log


def test_sandfoam_times_out_without_input(tmp_path, profile):
    s, g = make_solver(profile, tmp_path, timeout_s=1.5)
    with g:
        g.execute(tmp_path)
        g.step(1.0, 0.0)
        rc, waited = wait_exit(g.proc, 30)  # the coupler sends nothing more
    assert rc != 0 and 1.4 < waited < 10
    log = (tmp_path / "gas" / "log.sandFoam").read_text()
    assert "no input from the coupler within 1.5 s" in log and "to_gas.000000002.bin" in log


def test_bad_input_is_refused_and_reported(tmp_path, profile):
    s, g = make_solver(profile, tmp_path)
    with g:
        g.execute(tmp_path)
        alpha = np.ones(g.n_cells)
        alpha[5] = np.nan
        with pytest.raises(SolverFailed, match="non-finite value") as err:
            g.step(alpha, 0.0)
    assert "to_gas.000000001.bin" in str(err.value)


def test_python_side_reports_a_dead_solver(tmp_path, profile):
    s, g = make_solver(profile, tmp_path)
    with g:
        g.execute(tmp_path)
        g.proc.kill()
        t0 = time.monotonic()
        with pytest.raises(SolverFailed, match="sandFoam exited") as err:
            g.step(1.0, 0.0)
        assert time.monotonic() - t0 < 2.0
    assert "run directory" in str(err.value)
