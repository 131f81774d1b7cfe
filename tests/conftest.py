"""Shared fixtures. Solver binaries are required: a missing one fails, never skips."""

from __future__ import annotations

import shutil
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


def case_dict(name: str) -> dict:
    """The parsed TOML of a case (a directory name under cases/ or a path below it)."""
    p = CASES / name
    if p.is_dir():
        p = p / "scene.toml"
    return tomllib.loads(p.read_text())
