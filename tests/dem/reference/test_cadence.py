"""The reference DEM's output steps and thermo log, shared by standalone and coupled runs."""

from __future__ import annotations

import numpy as np

from orchestrator.dem.reference import ReferenceEngine
from orchestrator.dem.reference import thermo
from orchestrator.rundir.cadence import AT_END, NEVER, Cadence
from orchestrator.scene import load_scene

from ...conftest import CASES


def test_stops_are_every_output_step_then_the_end():
    c = Cadence(last=13, output_every=4, thermo_every=6)
    assert list(c.stops(0, 13)) == [4, 6, 8, 12, 13]
    assert list(c.stops(12, 13)) == [13]
    assert list(c.stops(10, 20, 5)) == [12, 15, 16, 18, 20]
    assert list(c.stops(10, 13, AT_END)) == [12, 13]
    assert c.thermo(12) and c.outputs(12) and not c.thermo(8)


def test_one_checkpoint_rule():
    every = Cadence(last=10, output_every=1, thermo_every=1, checkpoint_every=4)
    assert [n for n in range(11) if every.checkpoints(n)] == [0, 4, 8, 10]
    at_end = Cadence(last=10, output_every=1, thermo_every=1, checkpoint_every=AT_END)
    assert [n for n in range(11) if at_end.checkpoints(n)] == [10]
    never = Cadence(last=10, output_every=1, thermo_every=1, checkpoint_every=NEVER)
    assert not any(never.checkpoints(n) for n in range(11))
    sampled = Cadence(last=10, output_every=5, thermo_every=3)
    assert [n for n in range(11) if sampled.samples(n)] == [0, 3, 6, 9, 10]


def test_thermo_lines_are_the_only_lines_starting_with_a_digit():
    scene = load_scene(CASES / "binary-collision/hooke.toml")
    eng = ReferenceEngine(scene)
    head = thermo.header(scene, eng).splitlines()
    assert head[-1] == thermo.COLUMNS and not any(ln[:1].isdigit() for ln in head)
    fields = thermo.line(eng, 0.5).split()
    assert fields[:2] == ["0", str(eng.n)] and len(fields) == len(thermo.COLUMNS.split())
    assert np.isfinite([float(x) for x in fields[2:]]).all()
