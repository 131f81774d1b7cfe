"""The exchange records on their own (no solver)."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest

from orchestrator.errors import ResultReadError
from orchestrator.runtime.exchange import records as ex
from orchestrator.runtime.exchange.wait import wait_for_file
from orchestrator.gas.exchange import Exchange


def test_header_is_64_bytes_little_endian(tmp_path):
    data = np.arange(12.0).reshape(4, 3)
    path = tmp_path / ex.step_file("from_gas", 7)
    ex.write_record(path, ex.KIND_FROM_GAS, 7, data, time=0.25, flags=1)
    raw = path.read_bytes()
    assert len(raw) == 64 + 12 * 8
    assert raw[:8] == b"SANDXCH\x00"
    assert int.from_bytes(raw[8:12], "little") == ex.VERSION
    assert int.from_bytes(raw[12:16], "little") == ex.KIND_FROM_GAS
    assert int.from_bytes(raw[16:24], "little", signed=True) == 7
    assert int.from_bytes(raw[24:32], "little") == 4
    assert int.from_bytes(raw[32:40], "little") == 3
    assert int.from_bytes(raw[40:44], "little") == 1  # float64 LE
    assert np.frombuffer(raw[48:56], "<f8")[0] == 0.25
    assert int.from_bytes(raw[56:64], "little") == 96
    np.testing.assert_array_equal(np.frombuffer(raw[64:], "<f8").reshape(4, 3), data)
    assert path.name == "from_gas.000000007.bin"
    assert not list(tmp_path.glob(".*.tmp")), "the temporary file must be renamed away"


def test_round_trip(tmp_path):
    data = np.random.default_rng(1).normal(size=(1000, 5))
    path = tmp_path / "r.bin"
    ex.write_record(path, ex.KIND_TO_GAS, 3, data, time=1.5)
    rec = ex.read_record(path, kind=ex.KIND_TO_GAS, step=3, nrows=1000, ncols=5)
    assert rec.step == 3 and rec.time == 1.5
    np.testing.assert_array_equal(rec.data, data)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"kind": ex.KIND_FROM_GAS}, "record kind"),
        ({"step": 4}, "step 3, expected 4"),
        ({"nrows": 9}, "shape"),
        ({"ncols": 7}, "shape"),
    ],
)
def test_mismatch_names_the_file(tmp_path, kwargs, message):
    path = tmp_path / "x.bin"
    ex.write_record(path, ex.KIND_TO_GAS, 3, np.ones((10, 5)))
    with pytest.raises(ResultReadError, match=message) as err:
        ex.read_record(path, **kwargs)
    assert str(path) in str(err.value)


def test_bad_magic_truncation_and_nan(tmp_path):
    path = tmp_path / "x.bin"
    ex.write_record(path, ex.KIND_TO_GAS, 1, np.ones((10, 5)))
    raw = path.read_bytes()
    (tmp_path / "magic.bin").write_bytes(b"NOTSAND!" + raw[8:])
    with pytest.raises(ResultReadError, match="bad magic"):
        ex.read_record(tmp_path / "magic.bin")
    (tmp_path / "short.bin").write_bytes(raw[:-8])
    with pytest.raises(ResultReadError, match="truncated payload"):
        ex.read_record(tmp_path / "short.bin")
    (tmp_path / "head.bin").write_bytes(raw[:30])
    with pytest.raises(ResultReadError, match="truncated exchange header"):
        ex.read_record(tmp_path / "head.bin")
    bad = np.ones((10, 5))
    bad[6, 2] = np.nan
    ex.write_record(tmp_path / "nan.bin", ex.KIND_TO_GAS, 1, bad)
    with pytest.raises(ResultReadError, match=r"non-finite value nan in row 6, column 2"):
        ex.read_record(tmp_path / "nan.bin")
    with pytest.raises(ResultReadError, match="missing"):
        ex.read_record(tmp_path / "none.bin")


def test_wait_for_file_outcomes(tmp_path):
    path = tmp_path / "late.bin"

    def later():
        time.sleep(0.2)
        ex.write_record(path, ex.KIND_TO_GAS, 1, np.ones((2, 5)))

    t = threading.Thread(target=later)
    t.start()
    t0 = time.monotonic()
    assert wait_for_file(path, 5.0) == "ready"
    assert time.monotonic() - t0 < 1.0
    t.join()
    t0 = time.monotonic()
    assert wait_for_file(tmp_path / "never.bin", 0.3) == "timeout"
    assert 0.3 <= time.monotonic() - t0 < 1.5
    t0 = time.monotonic()
    assert wait_for_file(tmp_path / "never.bin", 30.0, alive=lambda: False) == "dead"
    assert time.monotonic() - t0 < 1.0


def test_exchange_dir_prepare_clears_stale_records(tmp_path):
    e = Exchange(tmp_path / "exchange")
    e.prepare()
    e.write_to_gas(1, np.ones(4), np.zeros(4), (0.0, 0.0, 0.0), time=0.1)
    e.request_stop()
    e.prepare(coupler_pid=os.getpid())
    assert not e.to_gas(1).exists() and not e.stop_file.exists()
    assert e.pid_file.read_text().strip() == str(os.getpid())


def test_doorbell_wakes_the_waiter_at_once_and_burns_no_cpu(tmp_path):
    """A reader blocked on its bell wakes when the writer rings after the rename, measures the
    lag, and spends (almost) no CPU while it waits."""
    from orchestrator.runtime.exchange.doorbell import Doorbell, bell_path, make_bells

    assert make_bells(tmp_path, ["reader"])
    path = tmp_path / "late.bin"
    reader = Doorbell(bell_path(tmp_path, "reader"))
    writer = Doorbell(bell_path(tmp_path, "reader"))

    written_from = []

    def later():
        time.sleep(0.3)
        written_from.append(time.monotonic())
        ex.write_record(path, ex.KIND_TO_GAS, 1, np.ones((2, 5)))
        writer.ring()

    t = threading.Thread(target=later)
    t.start()
    w0, c0 = time.monotonic(), time.process_time()
    assert wait_for_file(path, 5.0, alive=lambda: True, bell=reader) == "ready"
    woke = time.monotonic()
    waited, cpu = woke - w0, time.process_time() - c0
    t.join()
    # it blocked until the record was being written (timed from the writer's side: on a loaded
    # machine this thread may start waiting well after the writer started its 0.3 s sleep)
    assert woke >= written_from[0] and waited < 1.0
    assert cpu < 0.05 * waited, f"waiting burnt {cpu:.4f} s CPU in {waited:.3f} s"
    stats = reader.stats()
    assert stats["wakes"] == 1 and 0 <= stats["latency_max_s"] < 0.1
    # a ring that came before the wait (the record already there) is drained, not counted later
    path2 = tmp_path / "early.bin"
    ex.write_record(path2, ex.KIND_TO_GAS, 2, np.ones((2, 5)))
    writer.ring()
    assert wait_for_file(path2, 5.0, bell=reader) == "ready"
    assert np.isnan(reader.wait(0.0)), "the early ring must have been drained"
    reader.close()
    writer.close()


def test_doorbell_wait_still_sees_a_dead_peer_and_times_out(tmp_path):
    from orchestrator.runtime.exchange.doorbell import Doorbell, bell_path, make_bells

    assert make_bells(tmp_path, ["r"])
    bell = Doorbell(bell_path(tmp_path, "r"))
    t0 = time.monotonic()
    assert wait_for_file(tmp_path / "never.bin", 30.0, alive=lambda: False, bell=bell) == "dead"
    assert time.monotonic() - t0 < 1.0
    t0 = time.monotonic()
    assert wait_for_file(tmp_path / "never.bin", 0.3, bell=bell) == "timeout"
    assert 0.3 <= time.monotonic() - t0 < 1.5
    bell.close()


def test_no_bell_where_there_is_no_named_pipe(tmp_path):
    from orchestrator.runtime.exchange.doorbell import Doorbell

    (tmp_path / "x.bell").write_text("not a pipe")
    assert Doorbell.open(tmp_path / "x.bell") is None
    assert Doorbell.open(tmp_path / "missing.bell") is None


def test_exchange_prepare_makes_both_bells(tmp_path):
    from orchestrator.runtime.exchange.doorbell import is_bell

    e = Exchange(tmp_path / "exchange")
    e.prepare()
    assert is_bell(e.dir / "sandFoam.bell") and is_bell(e.dir / "coupler.bell")
    assert e.inbox is not None and e.outbox is not None
    e.close()
    e.prepare(bells=False)
    assert e.inbox is None and not (e.dir / "sandFoam.bell").exists()
