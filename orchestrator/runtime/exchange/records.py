"""The exchange record: one array per file, shared by every process of a coupled run.

A 64-byte little-endian header, then ``nrows x ncols`` little-endian float64 values,
row-major (all values of row 0 first). Files are written under a temporary name
(``.<name>.tmp``) in the same directory and renamed into place, so a reader never sees a
partial file. The kinds and columns of the gas records live in ``orchestrator.gas.exchange``,
those of the DEM records in ``orchestrator.dem.liggghts.exchange``; the whole protocol is in
docs/exchange-protocol.md, its C++ side in openfoam/sandFoam/sandExchange.C.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ...errors import ResultReadError

MAGIC = b"SANDXCH\x00"
VERSION = 1

KIND_MESH = 1
KIND_TO_GAS = 2
KIND_FROM_GAS = 3
KIND_TO_DEM = 4
KIND_FROM_DEM = 5
KIND_NAMES = {KIND_MESH: "mesh", KIND_TO_GAS: "to_gas", KIND_FROM_GAS: "from_gas", KIND_TO_DEM: "to_dem",
              KIND_FROM_DEM: "from_dem"}

DTYPE_FLOAT64_LE = 1

HEADER = np.dtype(
    [
        ("magic", "S8"),
        ("version", "<u4"),
        ("kind", "<u4"),
        ("step", "<i8"),
        ("nrows", "<u8"),
        ("ncols", "<u8"),
        ("dtype", "<u4"),
        ("flags", "<u4"),
        ("time", "<f8"),
        ("payload_bytes", "<u8"),
    ]
)
assert HEADER.itemsize == 64

STOP_FILE = "stop"


def step_file(prefix: str, step: int) -> str:
    """``to_gas.000000012.bin``: the record of one step."""
    return f"{prefix}.{step:09d}.bin"


@dataclass(frozen=True)
class Record:
    path: Path
    kind: int
    step: int
    time: float
    flags: int
    data: np.ndarray  # (nrows, ncols) float64


def write_record(path: Path, kind: int, step: int, data: np.ndarray, *, time: float = 0.0, flags: int = 0) -> None:
    """Write one record atomically (temporary name, then rename)."""
    path = Path(path)
    arr = np.ascontiguousarray(data, dtype="<f8")
    if arr.ndim != 2:
        raise ValueError(f"exchange records are 2D arrays; got shape {arr.shape}")
    head = np.zeros((), dtype=HEADER)
    head["magic"] = MAGIC
    head["version"] = VERSION
    head["kind"] = kind
    head["step"] = step
    head["nrows"] = arr.shape[0]
    head["ncols"] = arr.shape[1]
    head["dtype"] = DTYPE_FLOAT64_LE
    head["flags"] = flags
    head["time"] = time
    head["payload_bytes"] = arr.nbytes
    tmp = path.with_name("." + path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(head.tobytes())
        arr.tofile(fh)
    os.replace(tmp, path)


def read_record(
    path: Path,
    *,
    kind: Optional[int] = None,
    step: Optional[int] = None,
    nrows: Optional[int] = None,
    ncols: Optional[int] = None,
) -> Record:
    """Read one record and check magic, version, kind, step, shape, size and finiteness.

    Raises ResultReadError naming the file on any mismatch.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(HEADER.itemsize)
            if len(raw) != HEADER.itemsize:
                raise ResultReadError(f"{path}: truncated exchange header ({len(raw)} of 64 bytes)")
            head = np.frombuffer(raw, dtype=HEADER)[0]
            if bytes(head["magic"]).ljust(8, b"\x00") != MAGIC:
                raise ResultReadError(f"{path}: bad magic {bytes(head['magic'])!r}, not a sandstorm exchange file")
            if int(head["version"]) != VERSION:
                raise ResultReadError(f"{path}: protocol version {int(head['version'])}, expected {VERSION}")
            if kind is not None and int(head["kind"]) != kind:
                raise ResultReadError(
                    f"{path}: record kind {int(head['kind'])}, expected {kind} ({KIND_NAMES.get(kind, '?')})"
                )
            if step is not None and int(head["step"]) != step:
                raise ResultReadError(f"{path}: step {int(head['step'])}, expected {step}")
            if int(head["dtype"]) != DTYPE_FLOAT64_LE:
                raise ResultReadError(f"{path}: dtype code {int(head['dtype'])}, expected 1 (float64 little-endian)")
            n, m = int(head["nrows"]), int(head["ncols"])
            if (nrows is not None and n != nrows) or (ncols is not None and m != ncols):
                raise ResultReadError(f"{path}: shape ({n}, {m}), expected ({nrows}, {ncols})")
            if int(head["payload_bytes"]) != n * m * 8:
                raise ResultReadError(f"{path}: payload size {int(head['payload_bytes'])} does not match shape ({n}, {m})")
            # readinto, not np.fromfile: a signal (Ctrl-C) arriving inside np.fromfile on an open
            # file surfaced as a TypeError instead of the KeyboardInterrupt the run stops on
            buf = bytearray(n * m * 8)
            got = fh.readinto(buf)
            data = np.frombuffer(buf, dtype="<f8", count=got // 8)
    except FileNotFoundError:
        raise ResultReadError(f"{path}: exchange file is missing") from None
    except OSError as exc:
        raise ResultReadError(f"{path}: cannot read exchange file: {exc}") from None
    if data.size != n * m:
        raise ResultReadError(f"{path}: truncated payload ({data.size} of {n * m} values)")
    data = data.reshape(n, m)
    if not np.isfinite(data).all():
        bad = np.argwhere(~np.isfinite(data))[0]
        raise ResultReadError(f"{path}: non-finite value {data[bad[0], bad[1]]} in row {bad[0]}, column {bad[1]}")
    return Record(path, int(head["kind"]), int(head["step"]), float(head["time"]), int(head["flags"]), data)
