"""A niced orchestrator's solvers are niced too, though each runs in a session of its own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

AUTOGROUP = Path("/proc/self/autogroup")

CHILD = """
import os, sys, subprocess
from pathlib import Path
from orchestrator.process import ManagedProcess
os.nice(int(sys.argv[1]))
with ManagedProcess(["sleep", "30"], cwd=Path("."), stdout=subprocess.DEVNULL, name="sleeper") as p:
    print(Path(f"/proc/{p.pid}/autogroup").read_text().split()[-1], os.getsid(p.pid) == p.pid)
"""


@pytest.mark.skipif(not AUTOGROUP.exists(), reason="this kernel schedules without autogroups: nothing to carry")
@pytest.mark.parametrize("niceness", [0, 7])
def test_a_solver_in_its_own_session_keeps_the_orchestrators_niceness(niceness):
    root = Path(__file__).resolve().parents[1]
    group_nice = int(AUTOGROUP.read_text().split()[-1])
    out = subprocess.run([sys.executable, "-c", CHILD, str(niceness)], cwd=root, capture_output=True, text=True,
                         check=True).stdout.split()
    expected = max(niceness + int(subprocess.run(["nice"], capture_output=True, text=True).stdout), group_nice)
    assert out == [str(expected if expected > 0 else 0), "True"], out
