"""The file-exchange protocol between the coupler and sandFoam.

One record per file: a 64-byte little-endian header, then ``nrows x ncols``
little-endian float64 values, row-major (all values of cell 0 first). Files are
written under a temporary name (``.<name>.tmp``) in the same directory and
renamed into place, so a reader never sees a partial file. The full description
(who writes what, who waits for what, stop and failure handling) is in
docs/exchange-protocol.md; the C++ side is openfoam/sandFoam/sandExchange.C.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Literal, Optional

import numpy as np

from ..errors import ResultReadError

MAGIC = b"SANDXCH\x00"
VERSION = 1

KIND_MESH = 1
KIND_TO_GAS = 2
KIND_FROM_GAS = 3
KIND_NAMES = {KIND_MESH: "mesh", KIND_TO_GAS: "to_gas", KIND_FROM_GAS: "from_gas"}

DTYPE_FLOAT64_LE = 1
FLAG_TURBULENT = 1

MESH_COLUMNS = ("Cx", "Cy", "Cz", "V")
TO_GAS_COLUMNS = ("alpha", "Ksl", "Sx", "Sy", "Sz")
FROM_GAS_COLUMNS = ("Ux", "Uy", "Uz", "p", "nuEff", "k", "epsilon")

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

MESH_FILE = "mesh.bin"
STOP_FILE = "stop"
PID_FILE = "coupler.pid"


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


WaitOutcome = Literal["ready", "timeout", "dead"]


def wait_for_file(
    path: Path,
    timeout_s: float,
    alive: Optional[Callable[[], bool]] = None,
    *,
    poll_min_s: float = 5e-6,
    poll_max_s: float = 2e-4,
    alive_every_s: float = 0.05,
    expect_s: float = 0.0,
) -> WaitOutcome:
    """Poll for ``path`` with an escalating sleep (poll_min_s doubling to poll_max_s).

    ``expect_s``: the file is not expected before this many seconds (e.g. most of the
    last step's duration); the first sleep is that long, capped at ``alive_every_s``
    per sleep, so a long solve costs few wake-ups and the hand-over stays short.
    Returns "ready" when the file exists, "dead" as soon as ``alive()`` says the
    peer is gone (checked every ``alive_every_s``), "timeout" after ``timeout_s``.
    """
    p = os.fspath(path)
    exists = os.path.exists
    start = last = time.monotonic()
    while expect_s > 0 and not exists(p):
        chunk = min(expect_s, alive_every_s)
        time.sleep(chunk)
        expect_s -= chunk
        if alive is not None and not alive():
            return "ready" if exists(p) else "dead"
    sleep = poll_min_s
    while True:
        if exists(p):
            return "ready"
        now = time.monotonic()
        if alive is not None and now - last >= alive_every_s:
            last = now
            if not alive():
                return "ready" if exists(p) else "dead"
        if now - start > timeout_s:
            return "timeout"
        time.sleep(sleep)
        if sleep < poll_max_s:
            sleep = min(2.0 * sleep, poll_max_s)


class Exchange:
    """The exchange directory of one gas solver (one place per solver, not per rank)."""

    def __init__(self, directory: Path):
        self.dir = Path(directory)

    def to_gas(self, step: int) -> Path:
        return self.dir / step_file("to_gas", step)

    def from_gas(self, step: int) -> Path:
        return self.dir / step_file("from_gas", step)

    @property
    def mesh_file(self) -> Path:
        return self.dir / MESH_FILE

    @property
    def stop_file(self) -> Path:
        return self.dir / STOP_FILE

    @property
    def pid_file(self) -> Path:
        return self.dir / PID_FILE

    def prepare(self, coupler_pid: Optional[int] = None) -> None:
        """Create the directory empty of records (stale files would confuse a new run)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        for f in self.dir.iterdir():
            if f.is_file() and (f.suffix in (".bin", ".tmp") or f.name in (STOP_FILE, PID_FILE)):
                f.unlink()
        if coupler_pid is not None:
            tmp = self.dir / ("." + PID_FILE + ".tmp")
            tmp.write_text(f"{coupler_pid}\n")
            os.replace(tmp, self.pid_file)

    def write_to_gas(
        self, step: int, alpha: np.ndarray, ksl: np.ndarray, source: np.ndarray, *, time: float
    ) -> None:
        """The coupler's record for fluid step ``step``: alpha, Ksl (1/s), explicit source (m/s2)."""
        alpha = np.asarray(alpha, dtype=float)
        n = alpha.shape[0]
        data = np.empty((n, len(TO_GAS_COLUMNS)))
        data[:, 0] = alpha
        data[:, 1] = ksl
        data[:, 2:5] = np.broadcast_to(np.asarray(source, dtype=float), (n, 3))
        write_record(self.to_gas(step), KIND_TO_GAS, step, data, time=time)

    def read_from_gas(self, step: int, nrows: int) -> Record:
        return read_record(
            self.from_gas(step), kind=KIND_FROM_GAS, step=step, nrows=nrows, ncols=len(FROM_GAS_COLUMNS)
        )

    def read_mesh(self) -> Record:
        return read_record(self.mesh_file, kind=KIND_MESH, ncols=len(MESH_COLUMNS))

    def request_stop(self) -> None:
        tmp = self.dir / ("." + STOP_FILE + ".tmp")
        tmp.write_text("stop\n")
        os.replace(tmp, self.stop_file)
