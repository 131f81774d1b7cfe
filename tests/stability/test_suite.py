"""The hard-case suite: every case stays stable (no NaN, no lost grain, bounded energy) or is
refused up front with its code. Each case really runs LIGGGHTS or the reference DEM (and sandFoam)."""

from __future__ import annotations

import pytest

from orchestrator.stability import CASES, Case, format_table, main, run_case
from orchestrator.stability.cases import long_dry

STABLE = [c for c in CASES if c.expect == "stable"]
REFUSED = [c for c in CASES if c.expect == "refused"]


def _report(r):
    print(f"\nMEASURED\n{format_table([r])}\n{r.reason}")


@pytest.mark.solver
@pytest.mark.parametrize("case", STABLE, ids=[c.name for c in STABLE])
def test_stable_case_with_liggghts(case, tmp_path, liggghts_binary):
    r = run_case(case, tmp_path, "liggghts")
    _report(r)
    assert r.ok, r.reason
    m = r.metrics
    assert m["particles_lost"] == 0 and m["finite"]
    assert m["energy_ratio"] <= 1.01
    assert m["max_speed_m_s"] < m["speed_bound_m_s"]


REFERENCE = [pytest.param(c.name, marks=pytest.mark.solver) if "coupled" in c.tags else c.name  # coupled: sandFoam
             for name in ["stiff-quartz", "impact-10ms", "dense-overlap", "fine-particles"]
             for c in CASES if c.name == name]


@pytest.mark.parametrize("name", REFERENCE)
def test_stable_case_with_reference_dem(name, tmp_path):
    case = next(c for c in CASES if c.name == name)
    r = run_case(case, tmp_path, "reference")
    _report(r)
    assert r.ok, r.reason


@pytest.mark.parametrize("case", REFUSED, ids=[c.name for c in REFUSED])
def test_refused_case(case, tmp_path):
    r = run_case(case, tmp_path)
    assert r.verdict == "refused" and r.ok, r.reason
    assert f"[{case.refused_code}]" in r.reason
    assert "suggested" in r.reason or "refused above" in r.reason  # each refusal says what to change
    assert not (tmp_path / case.name).exists()  # refused before anything is written


def test_stable_case_that_is_refused_is_a_failure(tmp_path):
    def too_long_dt():
        data = long_dry()
        data["time"]["dem_dt_s"] = 1e-5
        return data

    r = run_case(Case("bad", "a stable case whose dt is refused", too_long_dt), tmp_path)
    assert not r.ok and r.verdict == "refused" and "[dt-contact]" in r.reason


def test_refusal_expected_but_accepted_is_a_failure(tmp_path):
    r = run_case(Case("bad", "expects a refusal", long_dry, expect="refused", refused_code="dt-contact"), tmp_path)
    assert not r.ok and r.verdict == "FAILED" and "accepted" in r.reason


def test_main_prints_table_and_exit_code(tmp_path, capsys):
    assert main(["--case", "refused", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "max |v| m/s" in out and "E ratio" in out and "mom imb" in out and "wall s" in out
    for c in REFUSED:
        assert f"{c.name}: ok refused" in out
    assert f"{len(REFUSED)} of {len(REFUSED)} cases as expected" in out
    assert main(["--case", "no-such-case"]) == 2
    assert main(["--list"]) == 0
