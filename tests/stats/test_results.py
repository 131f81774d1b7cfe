"""The analysis result: immutable, and the same after a trip through its dict form and the HDF5 store."""

from __future__ import annotations

import dataclasses

import h5py
import numpy as np
import pytest

from orchestrator.stats import Analysis, Options, analyse, load_run, sample_run
from orchestrator.stats.pipeline import grid_for
from orchestrator.stats.results import UNITS, Profiles
from orchestrator.stats.store import read_results, write_results

from .synth import write_saltation_run


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    d = tmp_path_factory.mktemp("results")
    write_saltation_run(d, 5, snapshots=12)
    run = load_run(d)
    opts = Options(bins=100, replicates=50)
    sample_run(run, d / "stats.h5", grid_for(run, opts))
    return analyse(d / "stats.h5", run, (0.0, 1.0), opts), d


def _same(a, b, path=""):
    """Equal nested dicts, ignoring key order (the store reads attributes and groups back by name)."""
    assert isinstance(b, dict) == isinstance(a, dict), path
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            _same(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, np.ndarray) or isinstance(a, float):
        np.testing.assert_array_equal(a, b, err_msg=path)
    else:
        assert a == b, path


def test_the_result_is_frozen(result):
    res, _ = result
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.window = None
    with pytest.raises(TypeError):
        res.binnings["extra"] = res.binnings["fine"]


def test_dict_form_round_trips_through_the_store(result):
    res, d = result
    tree = res.to_dict()
    assert list(tree) == ["window", "steady", "blocks", "surface", "series", "binnings", "Q_mean", "levels", "gas", "fit"]
    assert Analysis.from_dict(tree).to_dict().keys() == tree.keys()
    with h5py.File(d / "r.h5", "w") as h5:
        write_results(h5, "results/main", tree)
    with h5py.File(d / "r.h5", "r") as h5:
        back = Analysis.from_dict(read_results(h5, "results/main"))
    _same(tree, back.to_dict())
    assert back.fit.lambda_m.value == res.fit.lambda_m.value and back.gas.present is False


def test_every_profile_has_its_unit(result):
    res, _ = result
    assert set(UNITS) == {f.name for f in dataclasses.fields(Profiles)}
    for name, band in res.binnings["bins100"].profiles.items():
        assert band.unit == UNITS[name]
