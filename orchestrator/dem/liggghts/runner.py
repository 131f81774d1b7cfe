"""LIGGGHTS as a DEM solver: render the deck, run it as its own process, read the outputs."""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import Optional

from ...errors import SolverFailed
from ...output.incomplete import aside_note, set_aside_incomplete
from ...placement import initial_state
from ...process import ManagedProcess, exit_text
from ...scene import Scene
from ..base import DemResult, DemSolver, ProgressCallback
from ..results import collect_results
from .deck import DATA_FILE, DECK_FILE, render_data_file, render_deck
from .profile import LiggghtsProfile

THERMO_RE = re.compile(r"^\s*(\d+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")
ERROR_RE = re.compile(r"^(ERROR.*)$", re.MULTILINE)


class LiggghtsSolver(DemSolver):
    name = "liggghts"
    label = "LIGGGHTS"

    def __init__(self, scene: Scene, profile: Optional[LiggghtsProfile] = None, ranks: Optional[int] = None):
        super().__init__(scene)
        self.profile = profile or LiggghtsProfile.from_environment(ranks)

    def input_files(self) -> dict[str, str]:
        state = initial_state(self.scene)
        return {DECK_FILE: render_deck(self.scene), DATA_FILE: render_data_file(self.scene, state)}

    def command(self) -> list[str]:
        return self.profile.command("-in", DECK_FILE, "-log", "none", "-echo", "none")

    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None) -> float:
        run_dir = Path(run_dir)
        log = run_dir / self.log_name
        cmd = self.command()
        total = self.scene.time.steps
        t0 = time.perf_counter()
        try:
            with open(log, "wb") as out:
                proc = ManagedProcess(cmd, cwd=run_dir, stdout=out, env=self.profile.environment(), name="LIGGGHTS")
                with proc:
                    watcher = ThermoWatcher(log)
                    while proc.poll() is None:
                        time.sleep(0.25)
                        step = watcher.latest_step()
                        if progress and step is not None:
                            progress(step, total)
                    rc = proc.returncode
        except KeyboardInterrupt:
            set_aside_incomplete(run_dir)
            raise
        wall = time.perf_counter() - t0
        text = log.read_text(errors="replace")
        errors = ERROR_RE.findall(text)
        if rc != 0 or errors:
            reason = errors[0] if errors else f"LIGGGHTS {exit_text(rc)}"
            if "Lost atoms" in reason:
                reason = f"particles were lost: {reason} (a particle left the box or the contacts blew up)"
            exc = SolverFailed("LIGGGHTS", reason, command=cmd, run_dir=run_dir, log_file=log)
            exc.add_detail(aside_note(set_aside_incomplete(run_dir)))
            raise exc
        final = ThermoWatcher(log).latest_step()
        if final != total:
            raise SolverFailed(
                "LIGGGHTS", f"the run stopped at step {final} of {total}", command=cmd, run_dir=run_dir, log_file=log
            )
        if progress:
            progress(total, total)
        return wall

    def read_results(self, run_dir: Path) -> DemResult:
        return collect_results(self.scene, Path(run_dir), self.name, extra={"liggghts_version": self.profile.version()})


class ThermoWatcher:
    """Follows a growing LIGGGHTS log and reports the last thermo step seen."""

    def __init__(self, log: Path):
        self.log = log
        self.offset = 0
        self.partial = b""
        self.step: Optional[int] = None
        self.atoms: Optional[int] = None

    def latest_step(self) -> Optional[int]:
        try:
            with open(self.log, "rb") as fh:
                fh.seek(self.offset)
                chunk = fh.read()
        except OSError:
            return self.step
        self.offset += len(chunk)
        data = self.partial + chunk
        lines = data.split(b"\n")
        self.partial = lines.pop()
        for raw in lines:
            m = THERMO_RE.match(raw.decode("utf-8", errors="replace"))
            if m:
                self.step = int(m.group(1))
                self.atoms = int(m.group(2))
        return self.step

