"""Every malformed scene file in tests/scene/bad_scenes/ fails with its expected one-line messages.

Each file states what is wrong (``# malformed:``) and what the error must say
(``# expect:``); the CLI must exit non-zero without a traceback.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from orchestrator.cli import app

BAD_DIR = Path(__file__).parent / "bad_scenes"
FILES = sorted(BAD_DIR.glob("*.toml"))


def test_there_are_at_least_30():
    assert len(FILES) >= 30


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_bad_scene_file(path):
    expected = [ln[len("# expect: "):].strip() for ln in path.read_text().splitlines() if ln.startswith("# expect: ")]
    assert expected, f"{path.name} states no expected message"
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code == 2
    text = result.output
    assert "Traceback" not in text
    for piece in expected:
        assert piece in text, f"{piece!r} not in {text!r}"
    assert all(line.startswith(("error: ", str(path))) for line in text.strip().splitlines())
