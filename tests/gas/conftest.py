"""Fixtures of the gas-phase tests.

The OpenFOAM side (sandFoam, blockMesh, pimpleFoam) is required: a missing
solver is a test FAILURE with the fix in the message, never a skip.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from orchestrator.errors import SetupError  # noqa: E402
from orchestrator.gas import OpenFOAMProfile  # noqa: E402


@pytest.fixture(scope="session")
def profile() -> OpenFOAMProfile:
    try:
        prof = OpenFOAMProfile.detect()
        prof.tool("blockMesh")
    except SetupError as exc:
        pytest.fail(f"the gas solver is not usable: {exc}", pytrace=False)
    return prof
