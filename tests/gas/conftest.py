"""Fixtures of the gas-phase tests.

The OpenFOAM side (sandFoam, blockMesh, pimpleFoam) is required: a missing
solver is a test FAILURE with the fix in the message, never a skip.
"""

from __future__ import annotations

import pytest

from orchestrator.errors import SetupError
from orchestrator.gas import OpenFOAMProfile


@pytest.fixture(scope="session")
def profile() -> OpenFOAMProfile:
    try:
        prof = OpenFOAMProfile.detect()
        prof.tool("blockMesh")
    except SetupError as exc:
        pytest.fail(f"the gas solver is not usable: {exc}", pytrace=False)
    return prof
