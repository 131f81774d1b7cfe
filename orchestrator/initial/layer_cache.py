"""Generated rough layers kept on disk, so that a large one is deposited once per machine.

A 3D layer of tens of thousands of grains takes minutes to deposit (the deposition is pure
Python, grain by grain), and every command that needs the scene's particles (check, render,
run, each study point, a restart) would pay it again. A layer whose deposition took longer than
:data:`STORE_AFTER_S` is stored as ``<cache>/layers/<key>.npz`` (``${XDG_CACHE_HOME:-~/.cache}/
sandstorm``), the key a hash of the layer's parameters, of the depositing code and of NumPy's
version: the same inputs give the same grains, and any change to the method gives a new key.
Files are written under a temporary name and renamed; one that cannot be read is deposited again.
"""

from __future__ import annotations

import hashlib
import os
import time
from pathlib import Path
from typing import Callable

import numpy as np

STORE_AFTER_S = 2.0
"""Layers quicker to deposit than this are not stored (the tests make many small ones)."""


def cache_root() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sandstorm" / "layers"


def layer_key(params: tuple, code_file: Path) -> str:
    digest = hashlib.sha256(repr(params).encode())
    digest.update(Path(code_file).read_bytes())
    digest.update(np.__version__.encode())
    return digest.hexdigest()[:32]


def cached(params: tuple, code_file: Path, deposit: Callable[[], dict]) -> dict:
    """The arrays of a layer (``deposit()``'s dict of NumPy values), from the disk when stored."""
    path = cache_root() / f"{layer_key(params, code_file)}.npz"
    try:
        with np.load(path) as data:
            return {k: data[k] for k in data.files}
    except (OSError, ValueError, KeyError):
        pass
    t0 = time.perf_counter()
    arrays = deposit()
    if time.perf_counter() - t0 >= STORE_AFTER_S:
        _store(path, arrays)
    return arrays


def _store(path: Path, arrays: dict) -> None:
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(tmp, **arrays)
        os.replace(tmp, path)
    except OSError:
        try:
            tmp.unlink()
        except OSError:
            pass
