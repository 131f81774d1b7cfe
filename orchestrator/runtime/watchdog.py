"""Runtime checks of a run: they stop it with a clear :class:`SolverFailed` when it goes wrong.

The pre-flight (``orchestrator.checks.preflight``) refuses numbers that are unstable before a run
starts; the watchdog watches what the solvers actually produce. A coupled run calls it on
every exchange (``orchestrator.coupling.coupler``); a DEM driver can call
:meth:`Watchdog.check_particles` on any state it holds (the reference engine's arrays,
a LIGGGHTS snapshot or the worker's exchanged state).

What it checks, and the bound it uses:

- particle state (positions, velocities): every value finite; no particle lost (the count
  stays at ``particles.count`` plus any generated rough layer; a non-periodic coordinate outside the box is lost too);
  no particle faster than ``SPEED_FACTOR`` x the largest speed the scene can reach
  (:func:`speed_bound_m_s`: ``contact_theory.characteristic_impact_speed_m_s``, which
  already holds free fall over the box height, the initial speeds and 3 u*, raised to the
  release speed of the largest initial overlap). With a gas the bound is at least
  ``SPEED_FACTOR`` x 3 u* = 30 u*, the pre-flight's log-law bound of the gas speed.
- drag forces sent to the DEM: finite.
- void fraction: alpha_f is bounded to [alpha_min, 1] by the exchange step; the watchdog
  counts the cells that hit the bound (reported, not an error) and stops the run if a
  bounded value is still outside [alpha_min, 1] or not finite.
- gas state returned by sandFoam: U, p, nuEff, k, epsilon finite; |U| below
  ``GAS_SPEED_FACTOR`` x max(30 u*, the grains' largest reachable speed)
  (:func:`gas_speed_bound_m_s`); k below the square of that speed;
  k, epsilon, nuEff not negative. It also scans the sandFoam log as it grows for
  ``FOAM FATAL`` (an error) and ``bounding`` (k or epsilon clipped: counted and reported).

Every failure names the fluid step, the simulated time, the quantity, the particle (id)
or cell (index and centre) and the likely cause.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..checks.census import ParticleCensus, bounded_axes
from ..errors import SolverFailed
from ..checks import bounds
from ..checks.bounds import gas_speed_bound_m_s, speed_bound_m_s
from ..scene import Scene

LABEL = "watchdog"


@dataclass
class WatchdogReport:
    """What the watchdog saw over a run (for summaries and the stability suite)."""

    checks: int = 0
    max_speed_m_s: float = 0.0
    max_speed_particle: int = 0
    max_gas_speed_m_s: float = 0.0
    bounded_cells_max: int = 0
    bounded_cells_step: int = 0
    bounded_cells_total: int = 0
    bounded_cell_examples: list = field(default_factory=list)
    gas_bounding_lines: int = 0

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, list) else v) for k, v in self.__dict__.items()}


class Watchdog:
    """Runtime checks of one run; each ``check_*`` raises SolverFailed on a violation."""

    def __init__(self, scene: Scene, run_dir: Optional[Path] = None, *, speed_bound: Optional[float] = None,
                 gas_log: Optional[Path] = None, mesh=None):
        self.scene = scene
        self.run_dir = Path(run_dir) if run_dir is not None else None
        from ..initial.placement import particle_total

        self.n0 = particle_total(scene)  # the mobile grains and any generated frozen layer
        self.speed_bound = float(speed_bound) if speed_bound is not None else speed_bound_m_s(scene)
        self.gas_speed_bound = gas_speed_bound_m_s(scene)
        self.report = WatchdogReport()
        self.mesh = mesh
        self.gas_log = Path(gas_log) if gas_log is not None else None
        self._log_offset = 0
        self._log_partial = b""
        self._bounded_axes = bounded_axes(scene)

    # -------------------------------------------------------------- helpers
    def _where(self, step: int, time_s: float) -> str:
        return f"fluid step {step} (t = {time_s:.6g} s)" if self.scene.coupling is not None \
            else f"step {step} (t = {time_s:.6g} s)"

    def _fail(self, solver: str, reason: str, log_file: Optional[Path] = None) -> SolverFailed:
        return SolverFailed(solver, reason, run_dir=self.run_dir, log_file=log_file)

    def _cell(self, idx: int) -> str:
        if self.mesh is None:
            return f"cell {idx}"
        c = self.mesh.centres()[idx]
        return f"cell {idx} (centre x = {c[0]:.4g} m, y = {c[1]:.4g} m)"

    # -------------------------------------------------------------- particles
    def check_particles(self, step: int, time_s: float, ids, x, v, *, solver: str = "DEM",
                        log_file: Optional[Path] = None) -> None:
        """Finite state, particle count, box, speed bound. ``ids`` may be None (1..N)."""
        x = np.asarray(x, float)
        ids = np.arange(1, x.shape[0] + 1) if ids is None else np.asarray(ids)
        census = ParticleCensus.of(ids, x, v, self._bounded_axes, self.speed_bound)
        self.check_census(step, time_s, census, solver=solver, log_file=log_file)

    def check_census(self, step: int, time_s: float, census: ParticleCensus, *, solver: str = "DEM",
                     log_file: Optional[Path] = None) -> None:
        """The checks of :meth:`check_particles` on a census taken where the particles are
        (``orchestrator.checks.census``, with this watchdog's speed bound)."""
        c = census
        where = self._where(step, time_s)
        self.report.checks += 1
        if c.bad_force_id:
            value = [c.bad_force_x, c.bad_force_y, c.bad_force_z]
            raise self._fail("coupler", f"{where}: the drag force on particle {c.bad_force_id} is not finite"
                             f" ({value}); the gas velocity or the void fraction at it is not finite")
        if c.count != self.n0:
            lost = self.n0 - c.count
            raise self._fail(solver, f"{where}: particles lost: {self.n0} at start, {c.count} now"
                             f" ({lost} {'lost' if lost > 0 else 'created'}); a particle left the box or the"
                             " contacts blew up (time step too long?)", log_file)
        for what in ("position", "velocity"):
            pid = getattr(c, f"bad_{what}_id")
            if pid:
                value = [getattr(c, f"bad_{what}_{a}") for a in "xyz"]
                raise self._fail(solver, f"{where}: particle {pid} has a non-finite {what} {value}"
                                 f" ({getattr(c, f'bad_{what}_count')} particles affected); the contacts or the drag"
                                 " blew up (time step too long for the contact law or the drag response?)", log_file)
        if c.outside_id:
            lo, hi = next((lo, hi) for axis, lo, hi in self._bounded_axes if axis == c.outside_axis)
            raise self._fail(solver, f"{where}: particle {c.outside_id} was lost: {'xyz'[c.outside_axis]} ="
                             f" {c.outside_value_m:.6g} m is outside the box [{lo:g}, {hi:g}]"
                             f" ({c.outside} outside); it escaped through a wall (too fast for the"
                             " contact stiffness, or no wall there)", log_file)
        if c.fastest_id:
            if c.max_speed_m_s > self.report.max_speed_m_s:
                self.report.max_speed_m_s = c.max_speed_m_s
                self.report.max_speed_particle = c.fastest_id
            if c.max_speed_m_s > self.speed_bound:
                raise self._fail(solver, f"{where}: particle {c.fastest_id} moves at {c.max_speed_m_s:.4g} m/s,"
                                 f" above the bound {self.speed_bound:.4g} m/s ({bounds.SPEED_FACTOR:g} x the largest speed"
                                 f" the scene can reach); {c.above_bound} particles above it;"
                                 " likely an unresolved contact (dem_dt_s too long for the stiffness) or a"
                                 " diverging gas", log_file)

    # -------------------------------------------------------------- void fraction
    def check_void_fraction(self, step: int, time_s: float, voids, alpha_min: float) -> None:
        alpha = np.asarray(voids.alpha, float)
        where = self._where(step, time_s)
        bad = ~np.isfinite(alpha) | (alpha < alpha_min * (1 - 1e-12)) | (alpha > 1.0 + 1e-12)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise self._fail("coupler", f"{where}: alpha_f = {alpha[k]} in {self._cell(k)} is outside"
                             f" [alpha_min = {alpha_min:g}, 1] after bounding; a particle position is not finite"
                             " or the void-fraction model failed")
        n = int(voids.bounded_cells)
        self.report.bounded_cells_total += n
        if n > self.report.bounded_cells_max:
            self.report.bounded_cells_max = n
            self.report.bounded_cells_step = step
            if self.mesh is not None:
                raw = 1.0 - np.asarray(voids.solid_volume) / self.mesh.volumes()
                low = np.flatnonzero(raw < alpha_min)[:5]
                self.report.bounded_cell_examples = [(int(c), float(raw[c])) for c in low]

    # -------------------------------------------------------------- gas
    def check_gas(self, step: int, time_s: float, state, *, log_file: Optional[Path] = None) -> None:
        where = self._where(step, time_s)
        fields = (("U", state.U), ("p", state.p), ("nuEff", state.nu_eff), ("k", state.k), ("epsilon", state.epsilon))
        for name, arr in fields:
            arr = np.asarray(arr, float)
            flat = arr if arr.ndim == 1 else arr.reshape(arr.shape[0], -1)
            bad = ~np.isfinite(flat) if flat.ndim == 1 else ~np.isfinite(flat).all(axis=1)
            if bad.any():
                c = int(np.flatnonzero(bad)[0])
                raise self._fail("sandFoam", f"{where}: {name} is not finite in {self._cell(c)}"
                                 f" ({int(bad.sum())} cells); the gas solution diverged (CFL or drag too strong"
                                 " for the fluid step?)", log_file)
        speed = np.sqrt(np.einsum("ij,ij->i", state.U, state.U))
        c = int(np.argmax(speed)) if speed.size else 0
        if speed.size:
            self.report.max_gas_speed_m_s = max(self.report.max_gas_speed_m_s, float(speed[c]))
            if speed[c] > self.gas_speed_bound:
                raise self._fail("sandFoam", f"{where}: gas speed |U| = {speed[c]:.4g} m/s in {self._cell(c)} is above"
                                 f" the bound {self.gas_speed_bound:.4g} m/s; the gas solution diverged (fluid"
                                 " CFL too large?)", log_file)
        if state.turbulent:
            k_bound = self.gas_speed_bound**2
            kk = np.asarray(state.k, float)
            c = int(np.argmax(kk))
            if kk[c] > k_bound:
                raise self._fail("sandFoam", f"{where}: turbulent kinetic energy k = {kk[c]:.4g} m2/s2 in"
                                 f" {self._cell(c)} is above {k_bound:.4g} m2/s2 (the square of the gas speed"
                                 " bound); the k-epsilon solution diverged", log_file)
            for name, arr in (("k", kk), ("epsilon", np.asarray(state.epsilon, float)),
                              ("nuEff", np.asarray(state.nu_eff, float))):
                neg = arr < 0
                if neg.any():
                    c = int(np.flatnonzero(neg)[0])
                    raise self._fail("sandFoam", f"{where}: {name} = {arr[c]:.4g} < 0 in {self._cell(c)};"
                                     " the turbulence model diverged", log_file)
        self.scan_gas_log(step, time_s)

    LOG_FATAL = re.compile(rb"FOAM FATAL")
    LOG_BOUNDING = re.compile(rb"^bounding ", re.MULTILINE)

    def scan_gas_log(self, step: int, time_s: float) -> None:
        """Read what sandFoam appended to its log: count ``bounding`` lines, fail on FOAM FATAL."""
        if self.gas_log is None:
            return
        try:
            with open(self.gas_log, "rb") as fh:
                fh.seek(self._log_offset)
                chunk = fh.read()
        except OSError:
            return
        if not chunk:
            return
        self._log_offset += len(chunk)
        data = self._log_partial + chunk
        cut = data.rfind(b"\n") + 1
        whole, self._log_partial = data[:cut], data[cut:]
        self.report.gas_bounding_lines += len(self.LOG_BOUNDING.findall(whole))
        if self.LOG_FATAL.search(whole):
            raise self._fail("sandFoam", f"{self._where(step, time_s)}: the sandFoam log reports FOAM FATAL",
                             self.gas_log)
