"""GasSolver: the OpenFOAM gas phase of a run, driven as ONE persistent sandFoam process.

    solver = GasSolver(scene)
    solver.write_input(run_dir)            # case in run_dir/gas, blockMesh -> gas/log.blockMesh
    state0 = solver.execute(run_dir)       # starts sandFoam -coupled, returns the initial state
    for n in 1..N:
        state = solver.step(alpha, ksl, source)   # one fluid step through the exchange files
    solver.stop()                          # stop request; sandFoam writes its last time and exits 0
    results = solver.read_results(run_dir) # the latest OpenFOAM time directory

Standalone (no coupler): ``GasSolver(scene, options=case_options(scene, "standalone", ...),
fields={...})``, then ``execute`` marches to endTime and returns the wall time.
Every tool writes its own ``log.<tool>`` in the case directory.

On ``ranks`` > 1 MPI ranks the case is decomposed after blockMesh (log.decomposePar: blocks of
whole columns, orchestrator.gas.decomposition) and sandFoam runs ``-parallel`` under its own
mpirun; the exchange is unchanged (sandFoam's master gathers and scatters in the global cell
order). The processors' time directories are reconstructed (log.reconstructPar) when sandFoam
stops or ends, and for every checkpoint, so the readers only ever see a serial case.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping, Optional, Sequence

import numpy as np

from ..errors import ResultReadError, SetupError, SolverFailed
from ..runtime.process import share_priority
from ..rundir.layout import RunDir
from ..scene import Scene
from .case import CaseOptions, FieldValue, case_options, render_case, write_case
from .decomposition import Decomposition, decompose, plan, reconstruct
from ..runtime.exchange.records import Record
from .exchange import FLAG_TURBULENT, Exchange
from .foam_case import FoamCase
from .foamio import read_internal_field
from ..inputs.mesh import BlockMesh, block_mesh
from .profile import OpenFOAMProfile
from .tools import launch_command, run_tool, tool_env

CONTROL_DICT = "system/controlDict"
EXCHANGE_DIR = "exchange"
START_TIMEOUT_S = 120.0
KILL_GRACE_S = 5.0
"""mpirun's time to take its ranks down after SIGTERM, before the whole group gets SIGKILL"""
MESH_WRITE_PRECISION = 12
"""blockMesh's digits: 17 would keep the round-off of its grading, tilting the faces of a 2D
mesh by ~1e-19 and giving the gas an out-of-plane velocity; 12 rounds it away."""


@dataclass(frozen=True)
class GasState:
    """What sandFoam returns after a fluid step (cell-centre values, blockMesh order)."""

    step: int
    time: float
    U: np.ndarray  # (n, 3) m/s
    p: np.ndarray  # (n,) kinematic pressure m2/s2
    nu_eff: np.ndarray  # (n,) m2/s
    k: np.ndarray  # (n,) m2/s2 (zeros when laminar)
    epsilon: np.ndarray  # (n,) m2/s3 (zeros when laminar)
    turbulent: bool

    @classmethod
    def from_record(cls, rec: Record) -> "GasState":
        d = rec.data
        return cls(
            step=rec.step,
            time=rec.time,
            U=d[:, 0:3],
            p=d[:, 3],
            nu_eff=d[:, 4],
            k=d[:, 5],
            epsilon=d[:, 6],
            turbulent=bool(rec.flags & FLAG_TURBULENT),
        )


@dataclass(frozen=True)
class GasResults:
    """One OpenFOAM time directory of the case."""

    case_dir: Path
    time: float
    times: tuple[float, ...]
    mesh: BlockMesh
    U: np.ndarray
    p: np.ndarray
    nu_eff: Optional[np.ndarray]
    k: Optional[np.ndarray]
    epsilon: Optional[np.ndarray]
    alpha: np.ndarray

    def shear_stress(self, density: float) -> tuple[np.ndarray, np.ndarray]:
        """Row-averaged air shear stress rho alpha nuEff dU/dy on the interior y faces.

        Face values as the solver forms them: alpha nuEff interpolated linearly
        between the two cell centres, dU/dy the difference over their distance.
        Returns (face heights, stress in Pa).
        """
        if self.nu_eff is None:
            raise ResultReadError(f"{self.case_dir}: time {self.time} has no nuEff field")
        yc = self.mesh.y_centres
        u = self.mesh.by_rows(self.U[:, 0])
        g = self.mesh.by_rows(self.alpha * self.nu_eff)
        yf = self.mesh.y_edges[1:-1]
        w = (yf - yc[:-1]) / (yc[1:] - yc[:-1])
        g_f = (1 - w) * g[:-1] + w * g[1:]
        return yf, density * g_f * np.diff(u) / np.diff(yc)


@dataclass
class ExchangeTiming:
    """Coupler-side wall time of the exchange, accumulated over steps (s)."""

    steps: int = 0
    write_s: float = 0.0
    wait_s: float = 0.0
    wait_cpu_s: float = 0.0
    """CPU time the coupler burnt while waiting for sandFoam"""
    read_s: float = 0.0
    per_step: list = field(default_factory=list)  # round trip of each step (s)
    wake: dict = field(default_factory=dict)
    """the coupler's doorbell: wake-ups and their latency after sandFoam rang (empty: polled)"""


class GasSolver:
    """The gas phase of a run: the case, one sandFoam process, the exchange."""

    name = "sandFoam"

    def __init__(
        self,
        scene: Scene,
        profile: Optional[OpenFOAMProfile] = None,
        *,
        options: Optional[CaseOptions] = None,
        fields: Optional[Mapping[str, FieldValue]] = None,
        timeout_s: float = 60.0,
        exchange_dir: Optional[Path] = None,
        ranks: int = 1,
    ):
        if scene.gas is None:
            raise SetupError(f"scene {scene.name} has no [gas] section: no gas solver to run")
        self.scene = scene
        self.options = options or case_options(scene)
        self.fields = dict(fields or {})
        self.timeout_s = float(timeout_s)
        self.exchange_dir = Path(exchange_dir) if exchange_dir is not None else None
        self._profile = profile
        self.mesh = block_mesh(scene)
        self.n_cells = self.mesh.n_cells
        self.ranks = ranks
        self.decomposition: Optional[Decomposition] = plan(self.mesh, ranks) if ranks != 1 else None
        self.proc: Optional[subprocess.Popen] = None
        self.exchange: Optional[Exchange] = None
        self.case: Optional[Path] = None
        self.command: list[str] = []
        self.current_step = 0
        self.timing = ExchangeTiming()
        self._send_s = 0.0
        self._log_handle = None

    # ------------------------------------------------------------------
    @property
    def profile(self) -> OpenFOAMProfile:
        if self._profile is None:
            self._profile = OpenFOAMProfile.detect()
        return self._profile

    def _env(self) -> dict[str, str]:
        return tool_env(self.profile, self.case)

    @staticmethod
    def case_dir(run_dir: Path) -> Path:
        """Absolute: OpenFOAM tools run with the case as working directory and as -case."""
        return RunDir(Path(run_dir).resolve()).gas

    @property
    def log_file(self) -> Path:
        assert self.case is not None
        return self.case / f"log.{self.name}"

    # ------------------------------------------------------------------
    def write_input(self, run_dir: Path) -> Path:
        """Render the case into run_dir/gas and mesh it (log.blockMesh). Returns the case dir."""
        case = self.case_dir(run_dir)
        case.mkdir(parents=True, exist_ok=True)
        files = render_case(self.scene, self.options, fields=self.fields)
        mesh_options = replace(self.options, write_precision=MESH_WRITE_PRECISION)
        write_case({**files, CONTROL_DICT: render_case(self.scene, mesh_options, fields=self.fields)[CONTROL_DICT]},
                   case)
        self.case = case
        self._merge_processors()
        self.run_tool("blockMesh", [])
        owner = case / "constant" / "polyMesh" / "owner"
        if not owner.is_file():
            raise SolverFailed("blockMesh", "no mesh was written", run_dir=case, log_file=case / "log.blockMesh")
        write_case({CONTROL_DICT: files[CONTROL_DICT]}, case)
        if self.decomposition is not None:
            decompose(self.profile, case, self.scene, self.ranks, self.options.mode, self.options.start_time)
        return case

    def _merge_processors(self) -> None:
        """Before a case is set up again (a restart, on any rank count): the time directories an
        earlier parallel run left in processor*/ and not yet in the case are reconstructed, then
        the processor directories go (a parallel run decomposes afresh)."""
        procs = FoamCase(self.case).processors
        if not procs:
            return
        if (procs[0] / "constant" / "polyMesh").is_dir():
            reconstruct(self.profile, self.case)
        for p in procs:
            shutil.rmtree(p)

    def run_tool(self, tool: str, args: Sequence[str], *, log_name: Optional[str] = None, ranks: int = 1) -> float:
        """Run an OpenFOAM program in the case (argv list, log.<tool>); returns wall time."""
        assert self.case is not None, "write_input first"
        return run_tool(self.profile, self.case, tool, args, ranks=ranks, log_name=log_name)

    def checkpoint_time(self, time_s: float) -> str:
        """The serial time directory of a checkpoint at ``time_s`` (reconstructed when parallel)."""
        assert self.case is not None, "execute first"
        return FoamCase(self.case).written_time(time_s, lambda: self.profile)

    def reconstruct(self, up_to: Optional[str] = None) -> None:
        """The processors' new time directories (up to ``up_to``) as serial ones in the case
        (log.reconstructPar); nothing for a serial run."""
        if self.decomposition is not None and self.case is not None:
            reconstruct(self.profile, self.case, up_to)

    # ------------------------------------------------------------------
    def execute(self, run_dir: Path, *, coupler_pid: Optional[int] = None, first_step: int = 0):
        """Coupled mode: start sandFoam and return the initial GasState (of fluid step
        ``first_step``: a restart starts from the time directory of options.start_time).
        Standalone mode: march to endTime; return the wall time in s."""
        case = self.case_dir(run_dir)
        if self.case is None:
            self.case = case
        if not (case / "constant" / "polyMesh" / "owner").is_file():
            raise SetupError(f"{case} has no mesh: call write_input first")
        if self.options.mode == "standalone":
            wall = self.run_tool(self.name, [], ranks=self.ranks)
            self.reconstruct()
            return wall
        return self.start(coupler_pid=coupler_pid, first_step=first_step)

    def start(self, *, coupler_pid: Optional[int] = None, first_step: int = 0) -> GasState:
        if self.proc is not None:
            raise SetupError("sandFoam is already running for this solver")
        assert self.case is not None
        pid = os.getpid() if coupler_pid is None else coupler_pid
        # default <case>/exchange; a tmpfs directory (e.g. under /dev/shm) saves file-system time
        self.exchange = Exchange(self.exchange_dir or (self.case / EXCHANGE_DIR))
        self.exchange.prepare(coupler_pid=pid)
        self.command = launch_command(self.profile, self.ranks, [
            str(self.profile.sandfoam),
            "-case", str(self.case),
            "-coupled",
            "-exchange", str(self.exchange.dir),
            "-couplerPid", str(pid),
            "-timeout", f"{self.timeout_s:g}",
        ])
        self._log_handle = open(self.log_file, "w")
        try:
            # a process group of its own: a kill takes mpirun and every rank with it
            self.proc = subprocess.Popen(
                self.command, cwd=self.case, env=self._env(), stdout=self._log_handle, stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        except OSError as exc:
            self._log_handle.close()
            raise SetupError(f"cannot start {self.command[0]}: {exc}") from None
        share_priority(self.proc.pid)
        self.current_step = first_step
        self.timing = ExchangeTiming()
        return self._receive(first_step, max(self.timeout_s, START_TIMEOUT_S), timed=False)

    def _alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    @property
    def running(self) -> bool:
        """sandFoam's process is up."""
        return self._alive()

    @property
    def pid(self) -> Optional[int]:
        return self.proc.pid if self.proc is not None else None

    @property
    def exchange_path(self) -> Optional[Path]:
        """The exchange directory of the running solver (None before ``execute``)."""
        return self.exchange.dir if self.exchange is not None else None

    def _failed(self, reason: str) -> SolverFailed:
        if self._log_handle is not None:
            self._log_handle.flush()
        return SolverFailed(self.name, reason, command=self.command, run_dir=self.case, log_file=self.log_file)

    def send(self, step: int, alpha: FieldValue, ksl: FieldValue, source: FieldValue) -> None:
        """Write the coupler's record of fluid step ``step`` (alpha, Ksl in 1/s, source in m/s2)."""
        if self.exchange is None or self.proc is None:
            raise SetupError("sandFoam is not running: call execute first")
        n = self.n_cells
        t0 = time.perf_counter()
        alpha = np.broadcast_to(np.asarray(alpha, dtype=float), (n,))
        ksl = np.broadcast_to(np.asarray(ksl, dtype=float), (n,))
        self.exchange.write_to_gas(step, alpha, ksl, source, time=step * self.options.delta_t)
        self._send_s = time.perf_counter() - t0
        self.timing.write_s += self._send_s

    def receive(self, step: int) -> GasState:
        return self._receive(step, self.timeout_s)

    def _receive(self, step: int, timeout_s: float, timed: bool = True) -> GasState:
        assert self.exchange is not None
        path = self.exchange.from_gas(step)
        t0, c0 = time.perf_counter(), time.process_time()
        # without a doorbell: sleep through most of the solve (the fastest recent step), then poll
        recent = self.timing.per_step[-20:]
        expect = 0.8 * (min(recent) - self._send_s) if recent else 0.0
        outcome = self.exchange.wait(path, timeout_s, self._alive, expect_s=max(0.0, expect))
        t1, c1 = time.perf_counter(), time.process_time()
        if outcome == "dead":
            rc = self.proc.poll() if self.proc else None
            self._close()
            raise self._failed(f"sandFoam exited (code {rc}) before writing step {step} ({path.name})")
        if outcome == "timeout":
            raise self._failed(f"no output for step {step} ({path.name}) within {timeout_s:g} s")
        rec = self.exchange.read_from_gas(step, self.n_cells)
        path.unlink()
        t2 = time.perf_counter()
        if timed:
            self.timing.wait_s += t1 - t0
            self.timing.wait_cpu_s += c1 - c0
            self.timing.read_s += t2 - t1
        self.current_step = step
        return GasState.from_record(rec)

    def step(self, alpha: FieldValue, ksl: FieldValue, source: FieldValue = (0.0, 0.0, 0.0)) -> GasState:
        """One fluid step: send the coupler's fields, wait for and return sandFoam's answer."""
        n = self.current_step + 1
        t0 = time.perf_counter()
        self.send(n, alpha, ksl, source)
        state = self.receive(n)
        self.timing.steps += 1
        self.timing.per_step.append(time.perf_counter() - t0)
        return state

    def stop(self, timeout_s: float = 60.0) -> int:
        """Ask sandFoam to stop (it writes its last time directory), wait for it and, on several
        ranks, reconstruct its time directories."""
        if self.proc is None:
            return 0
        if self.proc.poll() is None and self.exchange is not None:
            self.exchange.request_stop()
        try:
            rc = self.proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.kill()
            raise self._failed(f"did not stop within {timeout_s:g} s of the stop request; killed") from None
        self._close()
        if rc != 0:
            raise self._failed(f"exit code {rc} after the stop request")
        self.reconstruct()
        return rc

    def kill(self) -> None:
        """End sandFoam's process group: SIGTERM (mpirun takes its ranks down), then SIGKILL."""
        if self.proc is not None:
            if self.proc.poll() is None:
                _signal_group(self.proc.pid, signal.SIGTERM)
                try:
                    self.proc.wait(timeout=KILL_GRACE_S)
                except subprocess.TimeoutExpired:
                    pass
            _signal_group(self.proc.pid, signal.SIGKILL)  # and any rank a dead mpirun left behind
            self.proc.wait()
        self._close()

    def _close(self) -> None:
        if self.exchange is not None and (self.proc is None or self.proc.poll() is not None):
            if self.exchange.inbox is not None:
                self.timing.wake = self.exchange.bell_stats()
            self.exchange.close()
        if self._log_handle is not None:
            self._log_handle.close()
            self._log_handle = None
        if self.proc is not None and self.proc.poll() is not None:
            _signal_group(self.proc.pid, signal.SIGKILL)  # a rank its dead mpirun left behind
            self.proc = None

    def __enter__(self) -> "GasSolver":
        return self

    def __exit__(self, *exc) -> None:
        self.kill()

    def export_vtk(self, run_dir: Path) -> Path:
        """foamToVTK over every time directory (log.foamToVTK): VTK/gas.vtm.series is the
        gas's time series for ParaView. Returns the VTK directory."""
        self.case = self.case_dir(run_dir)
        self.run_tool("foamToVTK", [])
        return self.case / "VTK"

    # ------------------------------------------------------------------
    def read_mesh(self) -> Record:
        """Cell centres and volumes as sandFoam wrote them (coupled mode)."""
        if self.exchange is None:
            raise SetupError("no exchange directory: call execute first")
        return self.exchange.read_mesh()

    def read_results(self, run_dir: Path, time_value: Optional[float] = None) -> GasResults:
        """Fields of the latest (or the given) time directory of the case."""
        case = self.case_dir(run_dir)
        times = FoamCase(case).times()
        if not times:
            raise ResultReadError(f"{case}: no time directories")
        if time_value is None:
            t, tdir = times[-1]
        else:
            match = [(t, p) for t, p in times if abs(t - time_value) <= 1e-9 * max(1.0, abs(time_value))]
            if not match:
                raise ResultReadError(f"{case}: no time directory {time_value}")
            t, tdir = match[0]
        n = self.n_cells

        def opt(name: str) -> Optional[np.ndarray]:
            return read_internal_field(tdir / name, n) if (tdir / name).is_file() else None

        alpha = opt("alpha")
        return GasResults(
            case_dir=case,
            time=t,
            times=tuple(x for x, _ in times),
            mesh=self.mesh,
            U=read_internal_field(tdir / "U", n),
            p=read_internal_field(tdir / "p", n),
            nu_eff=opt("nuEff"),
            k=opt("k"),
            epsilon=opt("epsilon"),
            alpha=alpha if alpha is not None else np.ones(n),
        )


def _signal_group(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass
