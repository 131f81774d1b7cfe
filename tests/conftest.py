"""Shared fixtures, the test markers and the rules that keep them honest.

Markers (declared in pyproject.toml, ``--strict-markers``):

    solver  the test starts LIGGGHTS (the binary or libliggghts), an OpenFOAM program (sandFoam,
            blockMesh, ...) or mpirun. ``make test-fast`` leaves these out.
    slow    pure Python, but over a minute on a loaded machine; ``make test-fast`` leaves these out.

Rules:

- Solver binaries are required: a missing one fails, never skips. Any skip is turned into a
  failure, and a ``solver`` test fails up front, naming what is missing, when a solver is not
  installed (``make setup`` installs them).
- ``--without-solvers`` hides the solvers behind stand-ins that exit 99 (and libliggghts from
  ctypes), so a test that starts a solver without the ``solver`` marker fails instead of quietly
  running one; ``make test-fast`` runs with it.
- The summary names every test that took over a minute without the ``slow`` marker.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import shutil
import signal
import tempfile
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"

SLOW_S = 60.0
"""a test over this (its call alone) should carry the ``slow`` marker"""
SOLVER_PROGRAMS = (
    "liggghts", "lmp", "sandFoam", "blockMesh", "pimpleFoam", "decomposePar", "reconstructPar", "foamToVTK",
    "foamFormatConvert", "wmake", "mpirun", "mpiexec", "orterun", "srun",
)
"""what --without-solvers hides, besides every program of the Debian packages below"""
SOLVER_PACKAGES = ("liggghts", "openfoam", "openmpi-bin")
HIDDEN_LIBRARY = "liggghts"
"""ctypes.CDLL of a library whose name holds this fails under --without-solvers"""
_SITECUSTOMIZE = f"""# written by tests/conftest.py (--without-solvers): LIGGGHTS' library cannot be loaded
import ctypes
import os

_CDLL = ctypes.CDLL


class _HiddenCDLL(_CDLL):
    def __init__(self, name, *args, **kwargs):
        if name and {HIDDEN_LIBRARY!r} in os.path.basename(str(name)).lower():
            raise OSError(f"{{name}}: hidden by the tests' --without-solvers")
        super().__init__(name, *args, **kwargs)


ctypes.CDLL = _HiddenCDLL
"""


def pytest_addoption(parser):
    parser.addoption("--without-solvers", action="store_true",
                     help="hide LIGGGHTS, OpenFOAM and MPI behind stand-ins that exit 99: a test that starts one"
                          " without the `solver` marker fails (make test-fast runs with it)")


def pytest_configure(config):
    config.stash[_SLOW_KEY] = []
    if config.getoption("--without-solvers"):
        config.stash[_HIDDEN_KEY] = _hide_solvers()


def pytest_unconfigure(config):
    hidden = config.stash.get(_HIDDEN_KEY, None)
    if hidden is not None:
        shutil.rmtree(hidden, ignore_errors=True)


_SLOW_KEY = pytest.StashKey[list]()
_HIDDEN_KEY = pytest.StashKey[Path]()


def _hide_solvers() -> Path:
    """Stand-ins for the solver programs first on PATH (and as SANDSTORM_SANDFOAM, SANDSTORM_LIGGGHTS),
    and a sitecustomize that stops ctypes loading libliggghts, here and in child Pythons."""
    top = Path(tempfile.mkdtemp(prefix="sandstorm-without-solvers-"))
    bin_dir, py_dir = top / "bin", top / "py"
    bin_dir.mkdir()
    py_dir.mkdir()
    names = set(SOLVER_PROGRAMS)
    for pkg in SOLVER_PACKAGES:
        listing = Path("/var/lib/dpkg/info") / f"{pkg}.list"
        if listing.is_file():
            names |= {Path(line).name for line in listing.read_text().splitlines()
                      if line.startswith("/usr/bin/") and line != "/usr/bin/"}
    for name in names:
        stand_in = bin_dir / name
        stand_in.write_text(f"#!/bin/sh\necho \"{name} is hidden by the tests' --without-solvers: a test that starts"
                            f" it needs @pytest.mark.solver\" >&2\nexit 99\n")
        stand_in.chmod(0o755)
    (py_dir / "sitecustomize.py").write_text(_SITECUSTOMIZE)
    os.environ["PATH"] = os.pathsep.join([str(bin_dir), os.environ.get("PATH", "")])
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(py_dir), os.environ.get("PYTHONPATH")]))
    os.environ["SANDSTORM_SANDFOAM"] = str(bin_dir / "sandFoam")
    os.environ["SANDSTORM_LIGGGHTS"] = str(bin_dir / "liggghts")
    os.environ.pop("FOAM_APPBIN", None)
    exec(compile(_SITECUSTOMIZE, "sitecustomize (--without-solvers)", "exec"), {})  # this process too
    return top


@functools.cache
def _missing_solvers() -> tuple[str, ...]:
    """What of LIGGGHTS, libliggghts, mpirun and the gas side (sandFoam, blockMesh) cannot be found."""
    from orchestrator.errors import SetupError
    from orchestrator.gas import OpenFOAMProfile

    missing = []
    if shutil.which(os.environ.get("SANDSTORM_LIGGGHTS", "liggghts")) is None:
        missing.append("the LIGGGHTS binary (Debian package liggghts)")
    if ctypes.util.find_library("liggghts") is None:
        missing.append("libliggghts (Debian package libliggghts-dev)")
    if shutil.which("mpirun") is None:
        missing.append("mpirun (Debian package openmpi-bin)")
    try:
        OpenFOAMProfile.detect().tool("blockMesh")
    except SetupError as exc:
        missing.append(f"the gas side: {exc}")
    return tuple(missing)


def pytest_runtest_setup(item):
    if item.get_closest_marker("solver") is None:
        return
    if item.config.stash.get(_HIDDEN_KEY, None) is not None:
        pytest.fail("a `solver` test, and --without-solvers hides the solvers (select with -m 'not solver')",
                    pytrace=False)
    missing = _missing_solvers()
    if missing:
        pytest.fail("a `solver` test, and the solvers are not all installed (run `make setup`; solver tests"
                    " fail, never skip): missing " + "; ".join(missing), pytrace=False)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A skip is a failure here: a missing solver or browser must never pass unnoticed in CI."""
    outcome = yield
    report = outcome.get_result()
    if report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped ({reason}), and this suite never skips: make it pass or fail"
    if report.when == "call" and report.duration > SLOW_S and item.get_closest_marker("slow") is None:
        item.config.stash[_SLOW_KEY].append((item.nodeid, report.duration))


def pytest_terminal_summary(terminalreporter, config):
    slow = config.stash.get(_SLOW_KEY, [])
    if slow:
        terminalreporter.section(f"over {SLOW_S:.0f} s without @pytest.mark.slow")
        for nodeid, seconds in sorted(slow, key=lambda x: -x[1]):
            terminalreporter.write_line(f"{seconds:7.1f} s  {nodeid}")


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
