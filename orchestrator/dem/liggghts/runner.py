"""LIGGGHTS as a DEM solver: render the deck, run it as its own process, read the outputs.

The deck writes a restart file every ``output.checkpoint_interval_s`` and at the end, each
followed by a ``sandstorm checkpoint <step>`` line; seeing that line in the log, the solver
moves the (then complete) file into a checkpoint (``orchestrator.rundir.checkpoint``).
``execute(..., restore=checkpoint)`` runs a deck that continues from one.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from typing import Optional

from ...rundir import checkpoint
from ...errors import SolverFailed
from ...output.incomplete import aside_note, set_aside_incomplete
from ...initial.placement import initial_state
from ...runtime.process import ManagedProcess, exit_text
from ...scene import Scene
from ..base import DemResult, DemSolver, ProgressCallback
from ..results import collect_results
from .deck import CHECKPOINT_FILE, CHECKPOINT_LINE, DATA_FILE, DECK_FILE, RESTART_DECK, render_data_file, render_deck
from .exchange import restart_file_name
from .profile import LiggghtsProfile

THERMO_RE = re.compile(r"^\s*(\d+)\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$")
ERROR_RE = re.compile(r"^(ERROR.*)$", re.MULTILINE)
CHECKPOINT_RE = re.compile(rf"^{CHECKPOINT_LINE} (\d+)\s*$")


class LiggghtsSolver(DemSolver):
    name = "liggghts"
    label = "LIGGGHTS"

    def __init__(self, scene: Scene, profile: Optional[LiggghtsProfile] = None, ranks: Optional[int] = None):
        super().__init__(scene)
        self.profile = profile or LiggghtsProfile.from_environment(ranks)

    def input_files(self) -> dict[str, str]:
        state = initial_state(self.scene)
        return {DECK_FILE: render_deck(self.scene), DATA_FILE: render_data_file(self.scene, state)}

    def command(self, deck: str = DECK_FILE) -> list[str]:
        return self.profile.command("-in", deck, "-log", "none", "-echo", "none")

    def execute(self, run_dir: Path, progress: Optional[ProgressCallback] = None,
                restore: Optional[Path] = None) -> float:
        run_dir = Path(run_dir)
        log = run_dir / self.log_name
        cmd = self.command(DECK_FILE if restore is None else self.write_restart_deck(run_dir, restore))
        total = self.scene.time.steps
        t0 = time.perf_counter()
        watcher = ThermoWatcher(log)
        try:
            with open(log, "wb") as out:
                proc = ManagedProcess(cmd, cwd=run_dir, stdout=out, env=self.profile.environment(), name="LIGGGHTS")
                with proc:
                    while proc.poll() is None:
                        time.sleep(0.25)
                        step = watcher.latest_step()
                        self.commit_checkpoints(run_dir, watcher)
                        if progress and step is not None:
                            progress(step, total)
                    rc = proc.returncode
        except KeyboardInterrupt:
            watcher.latest_step()
            self.commit_checkpoints(run_dir, watcher)
            set_aside_incomplete(run_dir)
            raise
        wall = time.perf_counter() - t0
        final = watcher.latest_step()
        self.commit_checkpoints(run_dir, watcher)
        text = log.read_text(errors="replace")
        errors = ERROR_RE.findall(text)
        if rc != 0 or errors:
            reason = errors[0] if errors else f"LIGGGHTS {exit_text(rc)}"
            if "Lost atoms" in reason:
                reason = f"particles were lost: {reason} (a particle left the box or the contacts blew up)"
            exc = SolverFailed("LIGGGHTS", reason, command=cmd, run_dir=run_dir, log_file=log)
            exc.add_detail(aside_note(set_aside_incomplete(run_dir)))
            raise exc
        if final != total:
            raise SolverFailed(
                "LIGGGHTS", f"the run stopped at step {final} of {total}", command=cmd, run_dir=run_dir, log_file=log
            )
        if progress:
            progress(total, total)
        return wall

    def write_restart_deck(self, run_dir: Path, restore: Path) -> str:
        """The deck that continues from the checkpoint ``restore``; returns its name."""
        info = checkpoint.read_info(Path(restore))
        rel = os.path.relpath(Path(restore) / CHECKPOINT_FILE, run_dir)
        (run_dir / RESTART_DECK).write_text(render_deck(self.scene, restart_file=rel, first_step=info.dem_step))
        return RESTART_DECK

    def commit_checkpoints(self, run_dir: Path, watcher: "ThermoWatcher") -> None:
        """Make a checkpoint of each restart file the log says is complete, in order."""
        for step in watcher.take_checkpoints():
            src = run_dir / restart_file_name(step)
            info = checkpoint.CheckpointInfo.dry(self.scene, self.name, step)
            checkpoint.save(run_dir, info, lambda staging: os.replace(src, staging / CHECKPOINT_FILE))

    def read_results(self, run_dir: Path) -> DemResult:
        return collect_results(self.scene, Path(run_dir), self.name, extra={"liggghts_version": self.profile.version()})


class ThermoWatcher:
    """Follows a growing LIGGGHTS log: the last thermo step seen, and the checkpoint lines."""

    def __init__(self, log: Path):
        self.log = log
        self.offset = 0
        self.partial = b""
        self.step: Optional[int] = None
        self.atoms: Optional[int] = None
        self.checkpoints: list[int] = []
        """steps whose restart file is complete, not yet taken"""

    def take_checkpoints(self) -> list[int]:
        taken, self.checkpoints = self.checkpoints, []
        return taken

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
            line = raw.decode("utf-8", errors="replace")
            m = THERMO_RE.match(line)
            if m:
                self.step = int(m.group(1))
                self.atoms = int(m.group(2))
            c = CHECKPOINT_RE.match(line)
            if c:
                self.checkpoints.append(int(c.group(1)))
        return self.step

