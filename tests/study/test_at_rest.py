"""A sweep point whose run ended early at rest (coupling.stop_at_rest_s) is listed "at rest", with
when, and is neither a failure nor a candidate setting."""

from __future__ import annotations

import json
from pathlib import Path

from orchestrator.study.cli import analyse_points, ended_at_rest
from orchestrator.study.plan import plan
from orchestrator.study.runner import RUN_DIR, PointRun
from orchestrator.study.spec import load_study
from orchestrator.study.table import AT_REST, build_rows

STUDY = Path(__file__).resolve().parents[2] / "cases" / "wind-tunnel" / "threshold" / "length-0.1m-sweep.toml"


def test_a_point_at_rest_is_listed_with_when(tmp_path):
    study = load_study(STUDY)
    points = plan(study)
    assert all(p.scene.coupling.stop_at_rest_s == 0.3 for p in points)
    rest, moving = points
    for p, summary in ((rest, {"ended_at_rest_s": 0.71, "at_rest_from_s": 0.41}),
                       (moving, {"ended_at_rest_s": None, "at_rest_from_s": None})):
        run = tmp_path / p.id / RUN_DIR
        run.mkdir(parents=True)
        (run / "summary.json").write_text(json.dumps(summary))
    assert ended_at_rest(tmp_path / rest.id / RUN_DIR) == (0.41, 0.71)
    assert ended_at_rest(tmp_path / moving.id / RUN_DIR) is None
    assert ended_at_rest(tmp_path / "nowhere") is None
    runs = {p.id: PointRun(p.id, "ok", 100.0, 90.0, 0, []) for p in points}
    metrics, notes, rested = analyse_points(study, [rest], runs, tmp_path)
    assert rested == {rest.id} and not metrics
    assert notes[rest.id].startswith("at rest from 0.41 s, ended there at 0.71 s")
    row = build_rows([rest], runs, metrics, notes, rested)[0]
    assert row.status == AT_REST and not row.qoi["Q_kg_m_s"].ok
