"""The coupler: owns time, and every fluid step exchanges drag and void fraction.

Per fluid step n (dt_f = dem_steps_per_fluid_step x dt_DEM):

1. from the particle state after step n-1: void fraction per cell, gas velocity at the
   particles (U of step n-1), drag coefficients, the gas's implicit sink and source;
2. the gas solver advances one step with them (sandFoam through its exchange files);
3. the particle drag force from the new gas velocity (equal and opposite to what the
   gas received, checked every step) goes to the DEM, which advances its DEM steps.

Both codes therefore see the same exchange whichever DEM is used. The live sand
transport rate Q(t) = sum m_p u_p,x / (L_x depth) is shown in the progress line and
written to ``transport.csv`` (rewritten, atomically, at every particle output).

The watchdog (``orchestrator.watchdog``) checks every exchanged state: particle states
(finite, count, box, speed bound), void fraction (bounded cells counted), drag forces
(finite) and the gas state (finite, bounded U and k; the sandFoam log scanned for
``FOAM FATAL`` and ``bounding``). On any failure, a dead solver or Ctrl-C the coupler
writes ``transport.csv`` so far and ``failure.txt`` (step, time, message), asks the other
solver to stop (each keeps what it wrote: VTK snapshots, the last OpenFOAM time), kills
what does not stop within ``STOP_GRACE_S`` and re-raises. While the run is live,
``pids.json`` in the run directory names the coupler, sandFoam and DEM process ids.

Checkpoints (``orchestrator.coupling.checkpoint``) are written every
``output.checkpoint_interval_s`` and after the last step; ``restart=True`` continues the
run from the last complete one (the reference DEM then repeats the uninterrupted run bit
for bit).
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from ..dem.registry import make_peer
from ..errors import SandstormError, SolverFailed
from ..output.incomplete import aside_note, set_aside_incomplete
from ..rundir import RunDir, write_atomic
from ..scene import Scene
from ..watchdog import Watchdog, WatchdogReport
from . import checkpoint
from .momentum import lag_carry, momentum_imbalance, particle_force, prepare_exchange

STOP_GRACE_S = 5.0
MOMENTUM_TOLERANCE = 1e-9
"""Largest allowed |sum F_p + gas momentum gain| / sum |F_p| in a step (round-off is ~1e-15)."""


@dataclass
class CouplingTiming:
    fluid_steps: int = 0
    prepare_s: float = 0.0
    gas_s: float = 0.0
    dem_s: float = 0.0
    startup_s: float = 0.0
    extra: dict = field(default_factory=dict)


@dataclass
class CoupledResult:
    run_dir: Path
    dem: str
    fluid_steps: int
    wall_time_s: float
    timing: CouplingTiming
    transport: np.ndarray  # (rows, 2) t, Q
    max_momentum_imbalance: float
    bounded_cells_max: int
    watchdog: Optional[WatchdogReport] = None


def transport_rate(scene: Scene, v: np.ndarray) -> float:
    """Q = sum m u_x / (L_x depth), kg m^-1 s^-1 (the integral of q(y) over the height)."""
    return float(scene.particles.mass_kg * v[:, 0].sum() / (scene.domain.length_x_m * scene.depth_m))


def run_coupled(
    scene: Scene,
    run_dir: Path,
    dem: str = "liggghts",
    progress: Optional[Callable[[int, int], None]] = None,
    live: Optional[dict] = None,
    max_fluid_steps: Optional[int] = None,
    restart: bool = False,
) -> CoupledResult:
    """Run the coupled scene in ``run_dir``; with ``restart`` continue from its last checkpoint."""
    from ..gas.case import case_options
    from ..gas.mesh import block_mesh
    from ..gas.solver import GasSolver

    c = scene.coupling
    gas_cfg = scene.gas
    mesh = block_mesh(scene)
    volumes = mesh.volumes()
    n_fluid = scene.fluid_steps
    if max_fluid_steps is not None:
        n_fluid = min(n_fluid, max_fluid_steps)
    k = c.dem_steps_per_fluid_step
    q_every = scene.fluid_steps_per_thermo
    # transport.csv is rewritten at every particle output: a long run's Q(t) can be watched
    csv_every = scene.fluid_steps_per_output
    # a run cut short by max_fluid_steps (benchmarks) writes no checkpoints
    ck_every = scene.fluid_steps_per_checkpoint if max_fluid_steps is None else -1
    timing = CouplingTiming()
    t_start = time.perf_counter()
    resumed = None
    if restart:
        ck_dir, info = checkpoint.for_restart(run_dir, scene, dem)
        checkpoint.prune_after(run_dir, info, GasSolver.case_dir(run_dir))
        checkpoint.set_aside_logs(run_dir, info.step)
        resumed = (ck_dir, info, checkpoint.load_coupler_state(ck_dir))
    gas = GasSolver(scene, options=case_options(scene, start_time=resumed[1].gas_time) if resumed else None)
    gas.write_input(run_dir)
    peer = make_peer(dem, scene, run_dir)
    peer.write_input()
    watch = Watchdog(scene, run_dir, mesh=mesh, gas_log=gas.log_file)
    dt_f = c.fluid_dt_s
    two_d = scene.domain.dimension == "2d"
    rows: list[tuple[float, float]] = []
    worst = 0.0
    bounded_max = 0
    carry = np.zeros((mesh.n_cells, 3))
    n0 = 0
    if resumed is not None:
        _, info, saved = resumed
        n0 = info.step
        rows = [tuple(r) for r in saved["transport"]]
        worst, bounded_max, carry = saved["worst"], saved["bounded"], saved["carry"]
    n = n0
    try:
        state = gas.execute(run_dir, coupler_pid=os.getpid(), first_step=n0)
        ids, x, v = peer.start(first_step=n0, last_step=n_fluid, checkpoint_every=ck_every,
                               restore=resumed[0] if resumed else None)
        _write_pids(run_dir, gas, peer)
        timing.startup_s = time.perf_counter() - t_start
        watch.check_particles(n0, n0 * dt_f, ids, x, v, solver=peer.label, log_file=peer.log_file)
        watch.check_gas(n0, n0 * dt_f, state, log_file=gas.log_file)
        u = in_plane(state.U, two_d)
        if resumed is None:
            rows.append((0.0, transport_rate(scene, v)))
        concurrent = c.schedule == "concurrent"
        for n in range(n0 + 1, n_fluid + 1):
            t_n = n * dt_f
            t0 = time.perf_counter()
            feed = prepare_exchange(scene, mesh, volumes, x, v, u, carry if concurrent else None)
            watch.check_void_fraction(n, t_n, feed.voids, c.alpha_min)
            bounded_max = max(bounded_max, feed.voids.bounded_cells)
            if concurrent:
                # both solvers advance at once; the particles feel the previous gas velocity
                force = particle_force(feed, u)
                watch.check_forces(n, t_n, ids, force)
                t1 = time.perf_counter()
                gas.send(n, feed.alpha, feed.ksl, feed.source)
                peer.send(n, force)
                state = gas.receive(n)
                t2 = t3 = time.perf_counter()
                x, v = peer.receive(n)
                t4 = time.perf_counter()
                watch.check_gas(n, t_n, state, log_file=gas.log_file)
                u = in_plane(state.U, two_d)
                if c.two_way:
                    carry = lag_carry(feed, force, u, gas_cfg.density_kg_m3, volumes, carry)
            else:
                t1 = time.perf_counter()
                state = gas.step(feed.alpha, feed.ksl, feed.source)
                watch.check_gas(n, t_n, state, log_file=gas.log_file)
                u = in_plane(state.U, two_d)
                t2 = time.perf_counter()
                force = particle_force(feed, u)
                watch.check_forces(n, t_n, ids, force)
                if c.two_way:
                    imbalance = momentum_imbalance(feed, force, u, gas_cfg.density_kg_m3, volumes)
                    worst = max(worst, imbalance)
                    if imbalance > MOMENTUM_TOLERANCE:
                        raise SolverFailed("coupler", f"momentum exchange unbalanced by {imbalance:.3g} at fluid"
                                           f" step {n} (t = {t_n:.6g} s)", run_dir=run_dir)
                t3 = time.perf_counter()
                x, v = peer.advance(n, force)
                t4 = time.perf_counter()
            watch.check_particles(n, t_n, ids, x, v, solver=peer.label, log_file=peer.log_file)
            timing.prepare_s += (t1 - t0) + (t3 - t2)
            timing.gas_s += t2 - t1
            timing.dem_s += t4 - t3
            timing.fluid_steps = n
            if n % q_every == 0 or n == n_fluid:
                q = transport_rate(scene, v)
                rows.append((t_n, q))
                if live is not None:
                    live["Q"] = q
            if n % csv_every == 0:
                _write_transport(run_dir, np.array(rows))
            if ck_every >= 0 and (n == n_fluid or (ck_every and n % ck_every == 0)):
                _write_checkpoint(scene, run_dir, dem, n, peer, gas.case, carry, rows, worst, bounded_max)
            if progress is not None:
                progress(n * k, n_fluid * k)
        peer.stop()
        gas.stop()
    except BaseException as exc:
        # a failure, a dead solver or Ctrl-C: keep what was written readable and stop the
        # other solver cleanly (its stop request, then a kill after a short grace)
        _write_transport(run_dir, np.array(rows) if rows else np.zeros((0, 2)))
        _write_failure(run_dir, exc, n, n * dt_f)
        _stop_quietly(peer, gas)
        note = aside_note(set_aside_incomplete(run_dir))
        if note:
            _write_failure(run_dir, exc, n, n * dt_f, note)
            if isinstance(exc, SandstormError):
                exc.add_detail(note)
        raise
    finally:
        peer.close()
        gas.kill()
        _remove_pids(run_dir)
        watch_report = watch.report
    transport = np.array(rows)
    _write_transport(run_dir, transport)
    timing.extra = {"gas_exchange": _gas_timing(gas), "dem_exchange": dict(peer.timing)}
    return CoupledResult(
        run_dir=run_dir,
        dem=dem,
        fluid_steps=timing.fluid_steps,
        wall_time_s=time.perf_counter() - t_start,
        timing=timing,
        transport=transport,
        max_momentum_imbalance=worst,
        bounded_cells_max=bounded_max,
        watchdog=watch_report,
    )


def in_plane(u_cells: np.ndarray, two_d: bool) -> np.ndarray:
    """The gas velocity the particles feel: in 2D without its z component, so no round-off of
    the gas can push a grain out of the plane (an out-of-plane seed grows: a sheared layer buckles)."""
    if not two_d:
        return u_cells
    out = np.array(u_cells, dtype=float)
    out[:, 2] = 0.0
    return out


def _write_checkpoint(scene: Scene, run_dir: Path, dem: str, n: int, peer, gas_case: Path, carry: np.ndarray,
                      rows: list, worst: float, bounded_max: int) -> None:
    """Build the checkpoint of fluid step n in staging and commit it (see coupling.checkpoint)."""
    t_n = n * scene.coupling.fluid_dt_s
    staging = checkpoint.begin(run_dir)
    peer.save_checkpoint(n, staging)
    checkpoint.save_coupler_state(staging, carry, np.array(rows), worst, bounded_max)
    info = checkpoint.CheckpointInfo(
        step=n, time_s=t_n, dem_step=n * scene.coupling.dem_steps_per_fluid_step, dem=dem,
        gas_time=checkpoint.gas_time_name(gas_case, t_n), scene=checkpoint.comparable(scene),
    )
    checkpoint.commit(run_dir, info)


def _gas_timing(gas) -> dict:
    t = gas.timing
    return {"steps": t.steps, "write_s": t.write_s, "wait_s": t.wait_s, "read_s": t.read_s}


def _write_transport(run_dir: Path, rows: np.ndarray) -> None:
    lines = ["time_s,transport_rate_kg_m_s"]
    lines += [f"{t:.9g},{q:.9g}" for t, q in rows]
    write_atomic(RunDir(run_dir).transport_csv, "\n".join(lines) + "\n")


def _write_pids(run_dir: Path, gas, peer) -> None:
    rec = {
        "coupler": os.getpid(),
        "sandFoam": gas.proc.pid if gas.proc is not None else None,
        "dem": peer.pid,
        "dem_solver": peer.name,
    }
    write_atomic(RunDir(run_dir).pids_json, json.dumps(rec) + "\n")


def _remove_pids(run_dir: Path) -> None:
    try:
        RunDir(run_dir).pids_json.unlink()
    except OSError:
        pass


def _write_failure(run_dir: Path, exc: BaseException, step: int, t: float, note: str = "") -> None:
    what = "interrupted (Ctrl-C)" if isinstance(exc, KeyboardInterrupt) else f"{type(exc).__name__}: {exc}"
    extra = f"{note}\n" if note else ""
    try:
        write_atomic(RunDir(run_dir).failure_txt, f"stopped at fluid step {step} (t = {t:.6g} s)\n{what}\n{extra}")
    except OSError:
        pass


def _stop_quietly(peer, gas) -> None:
    """Ask both solvers to stop (each writes its last output), killing whichever does not in time."""
    try:
        peer.stop(timeout_s=STOP_GRACE_S)
    except BaseException:
        pass
    try:
        if gas.proc is not None and gas.proc.poll() is None:
            gas.stop(timeout_s=STOP_GRACE_S)
    except BaseException:
        pass


def q_label(live: dict) -> Callable[[], str]:
    """Progress-line text with the live transport rate."""
    return lambda: f"Q = {live['Q']:.4g} kg/m/s" if "Q" in live and math.isfinite(live["Q"]) else ""
