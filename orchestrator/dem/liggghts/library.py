"""LIGGGHTS through its C library (``libliggghts.so``) with ctypes.

Used by the coupled-run worker: the deck is read once, then the worker advances
``run N pre no post no`` per fluid step, reading positions and velocities (read-only views)
and setting a per-particle external force without copying LIGGGHTS' arrays.
The external force lives in the per-atom array ``dragforce`` that ``fix couple/cfd/force``
(the deck's ``drag`` fragment) creates and adds to the force every DEM step.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from pathlib import Path
from typing import Optional

import numpy as np

from ...errors import SetupError

LIBRARY_NAMES = ("libliggghts.so.3", "libliggghts.so")
DRAG_FIX = "dragforce"


def _load() -> ctypes.CDLL:
    last = None
    for name in LIBRARY_NAMES:
        try:
            return ctypes.CDLL(name, mode=ctypes.RTLD_GLOBAL)
        except OSError as exc:
            last = exc
    raise SetupError(f"cannot load the LIGGGHTS library ({', '.join(LIBRARY_NAMES)}): {last};"
                     " run `make setup` (Debian package libliggghts-dev)")


class LiggghtsLibrary:
    """One LIGGGHTS instance: in this process alone, or on the ranks of ``comm`` (an MPI_Comm)."""

    def __init__(self, log_file: Optional[Path] = None, comm: Optional[ctypes.c_void_p] = None):
        self.lib = _load()
        lib = self.lib
        lib.lammps_open_no_mpi.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), ctypes.POINTER(ctypes.c_void_p)]
        lib.lammps_open.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), ctypes.c_void_p,
                                    ctypes.POINTER(ctypes.c_void_p)]
        lib.lammps_command.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_command.restype = ctypes.c_char_p
        lib.lammps_file.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_extract_atom.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_extract_atom.restype = ctypes.c_void_p
        lib.lammps_extract_global.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_extract_global.restype = ctypes.c_void_p
        lib.lammps_extract_fix.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_int,
                                           ctypes.c_int, ctypes.c_int]
        lib.lammps_extract_fix.restype = ctypes.c_void_p
        lib.lammps_get_natoms.argtypes = [ctypes.c_void_p]
        lib.lammps_get_natoms.restype = ctypes.c_int
        lib.lammps_close.argtypes = [ctypes.c_void_p]
        self.log_file = str(log_file) if log_file else "none"
        args = [b"liggghts", b"-screen", b"none", b"-log", self.log_file.encode()]
        argv = (ctypes.c_char_p * len(args))(*args)
        self.ptr = ctypes.c_void_p()
        if comm is None:
            lib.lammps_open_no_mpi(len(args), argv, ctypes.byref(self.ptr))
        else:
            lib.lammps_open(len(args), argv, comm, ctypes.byref(self.ptr))
        self.logging = True

    def file(self, path: Path) -> None:
        self.lib.lammps_file(self.ptr, str(path).encode())

    def command(self, cmd: str) -> None:
        self.lib.lammps_command(self.ptr, cmd.encode())

    def set_logging(self, on: bool) -> None:
        """Switch the log file on (append) or off; per-run thermo headers then stay out of it."""
        if on == self.logging or self.log_file == "none":
            return
        self.command(f"log {self.log_file} append" if on else "log none")
        self.logging = on

    @property
    def natoms(self) -> int:
        return int(self.lib.lammps_get_natoms(self.ptr))

    @property
    def nlocal(self) -> int:
        p = self.lib.lammps_extract_global(self.ptr, b"nlocal")
        return int(ctypes.cast(p, ctypes.POINTER(ctypes.c_int))[0])

    @property
    def timestep(self) -> int:
        p = self.lib.lammps_extract_global(self.ptr, b"ntimestep")
        return int(ctypes.cast(p, ctypes.POINTER(ctypes.c_int64))[0])

    @property
    def dt_s(self) -> float:
        p = self.lib.lammps_extract_global(self.ptr, b"dt")
        return float(ctypes.cast(p, ctypes.POINTER(ctypes.c_double))[0])

    def _array(self, p: int, rows: int, cols: int) -> np.ndarray:
        """A view of a LAMMPS double** (contiguous rows) as an (rows, cols) array."""
        if not p:
            raise SetupError("LIGGGHTS returned no data for a requested per-atom array")
        first = ctypes.cast(p, ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))[0]
        return np.ctypeslib.as_array(first, shape=(rows, cols))

    def ids(self) -> np.ndarray:
        n = self.nlocal
        p = self.lib.lammps_extract_atom(self.ptr, b"id")
        return np.ctypeslib.as_array(ctypes.cast(p, ctypes.POINTER(ctypes.c_int)), shape=(n,)).copy()

    def per_atom(self, name: str, writable: bool = True) -> np.ndarray:
        """A zero-copy (nlocal, 3) view of x, v, omega or f; valid until the next run (LIGGGHTS
        may then sort or grow its arrays). ``writable=False``: a view numpy refuses to write
        through, for code that must only read LIGGGHTS' state."""
        view = self._array(self.lib.lammps_extract_atom(self.ptr, name.encode()), self.nlocal, 3)
        view.flags.writeable = writable
        return view

    def external_force(self) -> np.ndarray:
        """The (nlocal, 3) drag force array ``dragforce`` of ``fix couple/cfd/force`` (writable view)."""
        return self._array(self.lib.lammps_extract_fix(self.ptr, DRAG_FIX.encode(), 1, 2, 0, 0), self.nlocal, 3)

    def close(self) -> None:
        if self.ptr:
            self.lib.lammps_close(self.ptr)
            self.ptr = ctypes.c_void_p()
