"""The project's OpenFOAM field reader refuses what it does not read, naming the file and the format."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.errors import ResultReadError
from orchestrator.gas.foamio import read_internal_field, write_field

BINARY_HEAD = (b"FoamFile\n{\n    version     2.0;\n    format      binary;\n    class       volVectorField;\n"
               b'    arch        "LSB;label=32;scalar=64";\n    object      U;\n}\n\n'
               b"dimensions      [0 1 -1 0 0 0 0];\n\ninternalField   nonuniform List<vector> 2(")


def test_a_binary_field_is_refused_by_its_format(tmp_path):
    path = tmp_path / "U"
    path.write_bytes(BINARY_HEAD + np.array([0.5, -1e-300, 0.0, 3.0, 0.25, 0.0]).tobytes() + b");\n")
    with pytest.raises(ResultReadError) as err:
        read_internal_field(path, 2)
    msg = str(err.value)
    assert msg.startswith(f"{path}: FoamFile format binary: only ascii is read") and "writeFormat ascii" in msg


def test_bytes_that_are_not_text_are_a_read_error(tmp_path):
    path = tmp_path / "U"
    write_field(path, "U", np.ones((2, 3)))
    path.write_bytes(path.read_bytes().replace(b"(1 1 1)", b"(\xff\xfe 1)", 1))
    with pytest.raises(ResultReadError, match="not an ASCII OpenFOAM field"):
        read_internal_field(path, 2)


def test_an_ascii_field_still_reads(tmp_path):
    path = tmp_path / "U"
    values = np.array([[0.5, -1e-300, 0.0], [3.0, 0.25, 0.0]])
    write_field(path, "U", values)
    np.testing.assert_array_equal(read_internal_field(path, 2), values)
