"""Shared fixtures. Solver binaries are required: a missing one fails, never skips."""

from __future__ import annotations

import shutil
import signal
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"


@pytest.fixture(scope="session")
def liggghts_binary() -> str:
    path = shutil.which("liggghts")
    if path is None:
        pytest.fail("LIGGGHTS is not installed (run `make setup`); solver tests must not be skipped")
    return path


def as_foreground() -> None:
    """Popen preexec_fn: the child takes Ctrl-C as a foreground program does. A test runner
    started as a background job ignores SIGINT, and exec would pass that on to the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def case_dict(name: str) -> dict:
    """The parsed TOML of a case (a directory name under cases/ or a path below it)."""
    p = CASES / name
    if p.is_dir():
        p = p / "scene.toml"
    return tomllib.loads(p.read_text())


def mini_quickstart(name: str, duration_s: float, *, contacts: bool, checkpoint_interval_s: float) -> dict:
    """The quickstart shrunk to 2 columns of gas cells and 300 grains, with output every 0.002 s:
    the scene of the restart tests (a checkpoint every few hundredths of its cost)."""
    d = case_dict("quickstart")
    d["name"] = name
    d["domain"].update(length_x_m=0.01, height_y_m=0.04)
    d["particles"].update(count=300, fill_y_max_m=0.0055)
    d["gas"]["mesh"].update(cells_x=2, cells_y=16, grading_y=4.0)
    d["time"]["duration_s"] = duration_s
    d["output"].update(particles_interval_s=0.002, thermo_interval_s=0.0005, contacts=contacts,
                       checkpoint_interval_s=checkpoint_interval_s)
    return d
