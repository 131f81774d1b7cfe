"""Checks that a ParaView collection file really opens: its XML, the files it names, what VTK reads."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path


def collection_rows(pvd: Path) -> list[dict]:
    """The DataSet rows of a .pvd (valid XML, a Collection), each with its file resolved and present,
    and, for a multiblock .vtm, every file that one names present too."""
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection", root.attrib
    rows = []
    for ds in root.iter("DataSet"):
        path = pvd.parent / ds.get("file")
        assert path.is_file(), f"{pvd} names {ds.get('file')}, which does not exist"
        if path.suffix == ".vtm":
            for inner in ET.parse(path).getroot().iter("DataSet"):
                assert (path.parent / inner.get("file")).is_file(), f"{path} names a missing {inner.get('file')}"
        rows.append({"time": float(ds.get("timestep")), "part": int(ds.get("part")), "name": ds.get("name", ""),
                     "path": path})
    return rows


def vtm_time(path: Path) -> float:
    """The TimeValue foamToVTK stores in a gas .vtm."""
    for arr in ET.parse(path).getroot().iter("DataArray"):
        if arr.get("Name") == "TimeValue":
            return float(arr.text.split()[0])
    raise AssertionError(f"{path}: no TimeValue")
