"""The one wait loop asks in the documented order: record, stop file, dead peer, timeout; the same
with the doorbell and with polling."""

from __future__ import annotations

import threading
import time

import pytest

from orchestrator.runtime.exchange.directory import ExchangeDirectory
from orchestrator.runtime.exchange.wait import wait_for_file


@pytest.fixture(params=["bell", "poll"])
def side(request, tmp_path):
    me = ExchangeDirectory(tmp_path / "x", me="dem", peer="coupler")
    me.prepare(bells=request.param == "bell")
    assert (me.inbox is not None) == (request.param == "bell")
    yield me
    me.close()


def test_the_record_wins_over_a_stop_file_and_a_dead_peer(side):
    rec = side.record("to_dem", 3)
    rec.write_bytes(b"x")
    side.stop_file.write_text("stop\n")
    assert side.wait(rec, 5.0, alive=lambda: False, watch_stop=True) == "ready"


def test_a_stop_file_ends_the_wait_only_when_watched(side):
    side.stop_file.write_text("stop\n")
    rec = side.record("to_dem", 1)
    assert side.wait(rec, 5.0, watch_stop=True) == "stop"
    assert side.wait(rec, 0.2) == "timeout"


def test_a_dead_peer_is_looked_past_once_for_the_record_and_the_stop_file(tmp_path):
    rec, stop = tmp_path / "r.bin", tmp_path / "stop"

    def dies_after_writing(path):
        def alive():
            path.write_text("late")  # the peer's last act, seen only after it is found dead
            return False
        return alive

    assert wait_for_file(rec, 5.0, dies_after_writing(rec), stop_file=stop, alive_every_s=0.01) == "ready"
    rec.unlink()
    assert wait_for_file(rec, 5.0, dies_after_writing(stop), stop_file=stop, alive_every_s=0.01) == "stop"
    stop.unlink()
    assert wait_for_file(rec, 5.0, lambda: False, stop_file=stop, alive_every_s=0.01) == "dead"


def test_a_record_written_while_waiting_is_found_on_the_ring(side):
    peer = ExchangeDirectory(side.dir, me="coupler", peer="dem")
    peer.open_bells()
    rec = side.record("to_dem", 7)

    def write_later():
        time.sleep(0.1)
        rec.write_bytes(b"x")
        peer.ring()

    t = threading.Thread(target=write_later)
    t.start()
    t0 = time.monotonic()
    assert side.wait(rec, 5.0, alive=lambda: True) == "ready"
    t.join()
    peer.close()
    assert time.monotonic() - t0 < 2.0
