"""The sweep points of a study: the reference, then each knob's other values one at a time."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Optional

from ..scene import Scene
from .knobs import KNOBS, derive
from .spec import Study, apply_knob

REFERENCE_ID = "reference"


@dataclass(frozen=True)
class Point:
    id: str  # also the point's directory name
    knob: Optional[str]  # None for the reference
    value: Any
    scene: Scene
    window_s: tuple[float, float]
    needs_run: bool  # False: re-analyse the reference run (window_s)

    @property
    def label(self) -> str:
        return REFERENCE_ID if self.knob is None else f"{self.knob}={self.value}"


def point_id(knob: str, value: Any) -> str:
    return f"{knob}-" + re.sub(r"[^A-Za-z0-9_.-]", "_", str(value))


def plan(study: Study) -> list[Point]:
    """The reference point first, then every non-reference value of every knob (spec order)."""
    ref = study.reference
    t0, t1 = study.window_s
    points = [Point(REFERENCE_ID, None, None, _named(ref, REFERENCE_ID), (t0, t1), True)]
    for k in study.spec.knobs:
        for v in k.values:
            if v == k.reference:
                continue
            pid = point_id(k.name, v)
            scene = apply_knob(ref, k, v, study.path)
            window = (t0, t0 + float(v)) if k.name == "window_s" else (t0, t1)
            points.append(Point(pid, k.name, v, _named(scene, pid), window, KNOBS[k.name].needs_run))
    return points


def _named(scene: Scene, pid: str) -> Scene:
    return derive(scene, {"name": f"{scene.name}-{pid}"[:80]})
