"""The progress line's ETA uses the pace of this run, also when it is a restart that starts late."""

from orchestrator.runtime.progress import RunProgress, clock


def test_eta_of_a_restart_counts_from_where_it_started(capsys):
    p = RunProgress("case", dt_s=1e-3, enabled=False)
    p(500, 1000)  # a restart at half way: nothing done by this run yet
    assert p.eta(500, 1000, 10.0) == "unknown"
    assert p.eta(600, 1000, 10.0) == "40 s"  # 100 steps in 10 s, 400 to go
    assert capsys.readouterr().err == ""  # silent during the first seconds


def test_clock():
    assert [clock(s) for s in (0.4, 59, 61, 3599, 3600, 12000)] == [
        "0 s", "59 s", "1 min 1 s", "59 min 59 s", "1 h 0 min", "3 h 20 min"]
