"""A niced orchestrator's solvers are niced too, though each runs in a session of its own.

Where the kernel schedules by autogroup (Linux, outside a cgroup of its own) a new session starts
in a group at niceness 0 whatever its processes' nice values, so the orchestrator hands its
niceness on to the group. Elsewhere (a container's cgroup, where ``/proc/*/autogroup`` reads
empty) the plain nice value, inherited on fork, is what counts. The test checks the solver's
effective niceness either way."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

CHILD = """
import os, sys, subprocess
from pathlib import Path
from orchestrator.runtime.process import ManagedProcess
os.nice(int(sys.argv[1]))
with ManagedProcess(["sleep", "30"], cwd=Path("."), stdout=subprocess.DEVNULL, name="sleeper") as p:
    stat = Path(f"/proc/{p.pid}/stat").read_text()
    group = Path(f"/proc/{p.pid}/autogroup").read_text().split() if Path(f"/proc/{p.pid}/autogroup").exists() else []
    print(stat[stat.rindex(")") + 2:].split()[16], group[-1] if group else "-", os.getsid(p.pid) == p.pid)
"""


def group_niceness(autogroup: Path) -> int:
    """The niceness of a process's autogroup, 0 where the kernel schedules it by another group."""
    words = autogroup.read_text().split() if autogroup.exists() else []
    return int(words[-1]) if words else 0


@pytest.mark.parametrize("niceness", [0, 7])
def test_a_solver_in_its_own_session_keeps_the_orchestrators_niceness(niceness):
    root = Path(__file__).resolve().parents[2]
    own_nice = int(subprocess.run(["nice"], capture_output=True, text=True, check=True).stdout)
    own_group = group_niceness(Path("/proc/self/autogroup"))
    stat_nice, solver_group, new_session = subprocess.run(
        [sys.executable, "-c", CHILD, str(niceness)], cwd=root, capture_output=True, text=True,
        check=True).stdout.split()
    assert new_session == "True"
    assert int(stat_nice) == min(own_nice + niceness, 19)
    effective = max(int(stat_nice), 0 if solver_group == "-" else int(solver_group))
    assert effective == max(min(own_nice + niceness, 19), own_group, 0)
