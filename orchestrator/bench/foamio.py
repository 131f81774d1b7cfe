"""foamlib against the project's own reader (orchestrator.gas.foamio) on the gas cases of real runs.

    pip install 'foamlib<1.8'    # 1.8 and later need Python 3.12
    python -m orchestrator.bench.foamio RUN_DIR [RUN_DIR ...] [--large 100000 1000000]

For each run's ``gas/`` case: every field file of every time directory read both ways and
compared (surface fields such as phi with their face count), the median time to read U, p and
nut of the last time, U of every time (what ``sandstorm view`` and ``sandstorm report``
read) and writing U back. Then the last time directory is converted to binary by OpenFOAM's own foamFormatConvert
(in a temporary copy) and read again: foamlib against the ASCII values, foamio's refusal.
``--large N ...`` also times a random U of N cells written by ``foamio.write_field``. The
numbers and the decision they led to are in docs/openfoam-io.md.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..errors import ResultReadError, SandstormError
from ..gas.foamio import read_internal_field, time_dirs, write_field
from ..gas.profile import OpenFOAMProfile


def _foamlib():
    try:
        import foamlib
    except ImportError:
        raise SandstormError("foamlib is not installed: pip install 'foamlib<1.8' (Python 3.11)") from None
    return foamlib


def foamlib_internal(path: Path, n_cells: int) -> np.ndarray:
    """foamlib's internalField, a uniform value expanded to ``n_cells`` as foamio does."""
    value = np.asarray(_foamlib().FoamFieldFile(path).internal_field, dtype=float)
    if value.ndim == 0:
        return np.full(n_cells, float(value))
    if value.ndim == 1 and value.size == 3 and n_cells != 3:
        return np.tile(value, (n_cells, 1))
    return value


def cell_count(case: Path) -> int:
    m = re.search(r"nCells:\s*(\d+)", (case / "constant" / "polyMesh" / "owner").read_text())
    if not m:
        raise ResultReadError(f"{case}/constant/polyMesh/owner: no nCells in its note")
    return int(m.group(1))


def is_surface_field(path: Path) -> bool:
    head = path.read_bytes()[:2000].decode("utf-8", "replace")
    m = re.search(r"\bclass\s+(\w+)\s*;", head)
    return bool(m and m.group(1).startswith("surface"))


def median_ms(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def agreement(case: Path, n: int) -> tuple[int, float, list[str]]:
    """Files compared, the largest |foamio - foamlib|, and the files that disagreed in shape."""
    files, worst, bad = 0, 0.0, []
    for _, tdir in time_dirs(case):
        for f in sorted(p for p in tdir.iterdir() if p.is_file()):
            a = read_internal_field(f, None if is_surface_field(f) else n)
            b = foamlib_internal(f, n)
            files += 1
            if a.shape != b.shape:
                bad.append(f"{f.relative_to(case)}: {a.shape} against {b.shape}")
                continue
            worst = max(worst, float(np.max(np.abs(a - b))) if a.size else 0.0)
    return files, worst, bad


def binary_copy(case: Path, tdir: Path, into: Path) -> Path:
    """The case's mesh, system and one time directory, rewritten by foamFormatConvert as binary."""
    copy = into / "binary"
    for part in ("constant", "system"):
        shutil.copytree(case / part, copy / part)
    shutil.copytree(tdir, copy / tdir.name)
    control = copy / "system" / "controlDict"
    control.write_text(re.sub(r"^writeFormat\s+\w+;", "writeFormat     binary;", control.read_text(), flags=re.M))
    profile = OpenFOAMProfile.detect()
    env = {**profile.env(), "PWD": str(copy)}
    with open(copy / "log.foamFormatConvert", "w") as log:
        rc = subprocess.run([str(profile.tool("foamFormatConvert")), "-case", str(copy)], cwd=copy, env=env,
                            stdout=log, stderr=subprocess.STDOUT).returncode
    if rc != 0:
        raise SandstormError(f"foamFormatConvert failed ({rc}): {copy / 'log.foamFormatConvert'}")
    return copy / tdir.name


def report_write(field: Path, n: int, into: Path) -> None:
    """Time writing the field's values back: foamio's write_field, foamlib into a copy of the file."""
    values = read_internal_field(field, n)
    ours, theirs = into / "U.foamio", into / "U.foamlib"
    shutil.copy(field, theirs)

    def with_foamlib():
        _foamlib().FoamFieldFile(theirs).internal_field = values

    a = median_ms(lambda: write_field(ours, "U", values), 10)
    b = median_ms(with_foamlib, 10)
    same = np.array_equal(read_internal_field(theirs, n), values)
    print(f"  write U: foamio {a:.1f} ms, foamlib {b:.1f} ms (reads back identical: {same})")


def report_case(case: Path, repeats: int) -> None:
    n = cell_count(case)
    times = time_dirs(case)
    files, worst, bad = agreement(case, n)
    print(f"{case}: {n} cells, {len(times)} time directories, {files} field files,"
          f" largest |foamio - foamlib| {worst:.3g}{'; shape differs: ' + '; '.join(bad) if bad else ''}")
    last = times[-1][1]
    for name in ("U", "p", "nut"):
        f = last / name
        if f.is_file():
            a = median_ms(lambda: read_internal_field(f, n), repeats)
            b = median_ms(lambda: foamlib_internal(f, n), repeats)
            print(f"  read {name}: foamio {a:.2f} ms, foamlib {b:.2f} ms ({b / a:.1f} x)")
    dirs = [p for _, p in times if (p / "U").is_file()]
    a = median_ms(lambda: [read_internal_field(p / "U", n) for p in dirs], 3)
    b = median_ms(lambda: [foamlib_internal(p / "U", n) for p in dirs], 3)
    print(f"  U of all {len(dirs)} times: foamio {a:.0f} ms, foamlib {b:.0f} ms")
    with tempfile.TemporaryDirectory() as tmp:
        report_write(last / "U", n, Path(tmp))
        binary = binary_copy(case, last, Path(tmp))
        fields = [p for p in sorted(binary.iterdir()) if p.is_file() and not is_surface_field(p)]
        same = [p.name for p in fields if np.array_equal(foamlib_internal(p, n), read_internal_field(last / p.name, n))]
        refused = []
        for p in fields:
            try:
                read_internal_field(p, n)
            except ResultReadError:
                refused.append(p.name)
        b = median_ms(lambda: foamlib_internal(binary / "U", n), repeats)
        print(f"  binary (foamFormatConvert): foamlib equals the ASCII values in {len(same)} of {len(fields)} fields,"
              f" reads U in {b:.2f} ms; foamio refuses {len(refused)} of {len(fields)}")


def report_large(cells: int, into: Path) -> None:
    path = into / f"U_{cells}"
    write_field(path, "U", np.random.default_rng(cells).normal(size=(cells, 3)))
    a = median_ms(lambda: read_internal_field(path, cells), 3)
    b = median_ms(lambda: foamlib_internal(path, cells), 3)
    same = np.array_equal(read_internal_field(path, cells), foamlib_internal(path, cells))
    print(f"random U of {cells} cells: foamio {a:.0f} ms, foamlib {b:.0f} ms ({b / a:.1f} x), identical: {same}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m orchestrator.bench.foamio", description=__doc__.splitlines()[0])
    p.add_argument("run_dirs", nargs="+", type=Path)
    p.add_argument("--repeats", type=int, default=30)
    p.add_argument("--large", type=int, nargs="*", default=[], metavar="N")
    a = p.parse_args(argv)
    try:
        print(f"foamlib {_foamlib().__version__}, Python {sys.version.split()[0]}")
        for run_dir in a.run_dirs:
            report_case(run_dir / "gas", a.repeats)
        with tempfile.TemporaryDirectory() as tmp:
            for cells in a.large:
                report_large(cells, Path(tmp))
    except SandstormError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    return 0


if __name__ == "__main__":
    sys.exit(main())
