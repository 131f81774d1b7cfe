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
