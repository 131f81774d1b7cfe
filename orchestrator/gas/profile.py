"""Where the OpenFOAM side lives: the sandFoam binary, the library of the bed closures, the
stock tools, their environment.

The profile is separate from the solver (ASE-style): the same GasSolver runs
against Debian's OpenFOAM v1912 (``WM_PROJECT_DIR=/usr/share/openfoam``) or a
user's own sourced installation. The build script installs sandFoam in
``<cache>/bin`` and the closures' library ``libsandTurbulenceModels.so`` in
``<cache>/lib``; every program of the profile gets that directory on
``LD_LIBRARY_PATH``, so a stock solver loads the closures with
``libs ("libsandTurbulenceModels.so");`` in its controlDict.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import subprocess
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Optional, Sequence

from ..errors import SetupError

DEBIAN_PROJECT_DIR = Path("/usr/share/openfoam")
BUILD_SCRIPT = "scripts/build-openfoam-app.sh"
CLOSURE_LIBRARY = "libsandTurbulenceModels.so"
"""the library of the bed closures (openfoam/sandTurbulenceModels), beside sandFoam's bin/ in lib/"""


GAS_LAUNCHER_ENV = "SANDSTORM_GAS_LAUNCHER"


def gas_launch_prefix() -> list[str]:
    """What goes before sandFoam in a coupled run: SANDSTORM_GAS_LAUNCHER split as a shell
    would (e.g. ``srun --exact -n 1``, a job step of its own in a SLURM job), else nothing."""
    return shlex.split(os.environ.get(GAS_LAUNCHER_ENV, ""))


def cache_dir() -> Path:
    """``${XDG_CACHE_HOME:-$HOME/.cache}/sandstorm`` (the build script's cache)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sandstorm"


def _checkout_tree(name: str) -> Optional[Path]:
    src = Path(__file__).resolve().parents[2] / "openfoam" / name
    return src if src.is_dir() else None


def app_source_dir() -> Optional[Path]:
    """openfoam/sandFoam of a source checkout, or None in an installed package."""
    return _checkout_tree("sandFoam")


def library_source_dir() -> Optional[Path]:
    """openfoam/sandTurbulenceModels (the closures' library) of a source checkout, or None."""
    return _checkout_tree("sandTurbulenceModels")


def app_source_hash(src: Path) -> str:
    """The sha256 of one source tree, as the build script's ``tree_hash`` (same files, same
    order, same bytes)."""
    names = []
    for p in src.rglob("*"):
        if not p.is_file():
            continue
        rel = "./" + p.relative_to(src).as_posix()
        if p.suffix in (".C", ".H") or rel in ("./Make/files", "./Make/options"):
            names.append(rel)
    h = hashlib.sha256()
    for rel in sorted(names, key=lambda s: s.encode()):
        h.update(rel.encode() + b"\n")
        h.update((src / rel[2:]).read_bytes())
    return h.hexdigest()


def source_hash(library_src: Path, app_src: Path) -> str:
    """The build script's stamp (``source_hash``): both trees, the library first."""
    text = f"sandTurbulenceModels {app_source_hash(library_src)}\nsandFoam {app_source_hash(app_src)}\n"
    return hashlib.sha256(text.encode()).hexdigest()


def library_dir(sandfoam: Path) -> Optional[Path]:
    """The directory of the closures' library: the lib/ beside the binary's bin/, else the
    cache's lib/; None when neither has it (a sandFoam of a user's own OpenFOAM, whose
    library is on its FOAM_USER_LIBBIN)."""
    for d in (Path(sandfoam).resolve().parent.parent / "lib", cache_dir() / "lib"):
        if (d / CLOSURE_LIBRARY).is_file():
            return d
    return None


def _find_sandfoam() -> Path:
    explicit = os.environ.get("SANDSTORM_SANDFOAM")
    if explicit:
        p = Path(explicit)
        if p.is_file() and os.access(p, os.X_OK):
            return p
        raise SetupError(f"SANDSTORM_SANDFOAM = {explicit} is not an executable file")
    built = cache_dir() / "bin" / "sandFoam"
    if built.is_file() and os.access(built, os.X_OK):
        if not (cache_dir() / "lib" / CLOSURE_LIBRARY).is_file():
            raise SetupError(
                f"{built} has no {CLOSURE_LIBRARY} in {cache_dir() / 'lib'}: run {BUILD_SCRIPT} (or scripts/setup.sh)"
            )
        app, lib = app_source_dir(), library_source_dir()
        stamp = built.with_name("sandFoam.sha256")
        checkable = app is not None and lib is not None and stamp.is_file()
        if checkable and stamp.read_text().strip() != source_hash(lib, app):
            raise SetupError(
                f"{built} is older than the source in openfoam/sandFoam or openfoam/sandTurbulenceModels:"
                f" run {BUILD_SCRIPT} (or scripts/setup.sh)"
            )
        return built
    on_path = shutil.which("sandFoam")
    if on_path:
        return Path(on_path)
    raise SetupError(
        f"the OpenFOAM application sandFoam is not built (looked in {built}, on PATH and in"
        f" SANDSTORM_SANDFOAM): run {BUILD_SCRIPT} (scripts/setup.sh does it)"
    )


DETECT_ENV = ("SANDSTORM_SANDFOAM", "XDG_CACHE_HOME", "HOME", "WM_PROJECT_DIR", "FOAM_APPBIN", "PATH")
"""The environment that decides what ``OpenFOAMProfile.detect`` finds."""


@lru_cache(maxsize=8)
def _detected(environment: tuple) -> "OpenFOAMProfile":
    return OpenFOAMProfile._find()


def _project_dir() -> Path:
    env = os.environ.get("WM_PROJECT_DIR")
    if env and (Path(env) / "etc" / "controlDict").is_file():
        return Path(env)
    if (DEBIAN_PROJECT_DIR / "etc" / "controlDict").is_file():
        return DEBIAN_PROJECT_DIR
    raise SetupError(
        "no OpenFOAM installation found: /usr/share/openfoam/etc/controlDict is missing"
        " (Debian package openfoam; scripts/setup.sh installs it) and WM_PROJECT_DIR is not set"
    )


@dataclass(frozen=True)
class OpenFOAMProfile:
    """Binary paths, environment and MPI launcher of the gas solver."""

    sandfoam: Path
    project_dir: Path
    tool_dirs: tuple[Path, ...] = ()
    mpi_launcher: tuple[str, ...] = ("mpirun",)
    extra_env: dict = field(default_factory=dict)
    library_dirs: tuple[Path, ...] = ()
    """put first on LD_LIBRARY_PATH: where libsandTurbulenceModels.so is"""

    @classmethod
    def detect(cls) -> "OpenFOAMProfile":
        """Find sandFoam and the OpenFOAM tools; SetupError naming the fix when missing. Found once
        per process and environment: a run that started with a binary ends with it (its VTK
        export, hours later, is not refused because the source tree changed meanwhile)."""
        return _detected(tuple(os.environ.get(v) for v in DETECT_ENV))

    @classmethod
    def _find(cls) -> "OpenFOAMProfile":
        sandfoam = _find_sandfoam()
        project = _project_dir()
        dirs = []
        for var in ("FOAM_APPBIN",):
            if os.environ.get(var):
                dirs.append(Path(os.environ[var]))
        launcher = shutil.which("mpirun") or shutil.which("mpiexec") or "mpirun"
        lib = library_dir(sandfoam)
        return cls(sandfoam=sandfoam, project_dir=project, tool_dirs=tuple(dirs), mpi_launcher=(launcher,),
                   library_dirs=(lib,) if lib is not None else ())

    def env(self) -> dict[str, str]:
        """The environment every OpenFOAM program of this profile needs."""
        env = dict(os.environ)
        env["WM_PROJECT_DIR"] = str(self.project_dir)
        env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")  # a coupled run has more ranks than cores
        if self.library_dirs:
            given = [d for d in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if d]
            env["LD_LIBRARY_PATH"] = os.pathsep.join([*map(str, self.library_dirs), *given])
        env.update(self.extra_env)
        return env

    def tool(self, name: str) -> Path:
        """A stock OpenFOAM program (blockMesh, pimpleFoam, foamToVTK ...)."""
        for d in self.tool_dirs:
            if (d / name).is_file():
                return d / name
        found = shutil.which(name)
        if not found:
            raise SetupError(f"the OpenFOAM tool {name} is not on PATH (Debian package openfoam; run scripts/setup.sh)")
        return Path(found)

    def mpi_command(self, nprocs: int, argv: Sequence[str]) -> list[str]:
        """``mpirun -np N argv... -parallel`` (``--allow-run-as-root`` as root): a gas case
        decomposed into N processor directories."""
        cmd = list(self.mpi_launcher) + ["-np", str(nprocs)]
        if os.geteuid() == 0:
            cmd.append("--allow-run-as-root")
        return cmd + list(argv) + ["-parallel"]

    @cached_property
    def version(self) -> str:
        """OpenFOAM version sandFoam was built against, e.g. ``v1912``."""
        try:
            out = subprocess.run(
                [str(self.sandfoam), "-help"], env=self.env(), capture_output=True, text=True, timeout=30
            ).stdout
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise SetupError(f"{self.sandfoam} does not run: {exc}") from None
        m = re.search(r"Using:\s*OpenFOAM-(\S*)\s*\((\d+)\)", out) or re.search(r"OpenFOAM-(v\d+)", out)
        if not m:
            raise SetupError(f"{self.sandfoam} -help did not print an OpenFOAM version")
        if m.lastindex and m.lastindex >= 2:
            return m.group(1) if m.group(1).startswith("v") else "v" + m.group(2)
        return m.group(1)
