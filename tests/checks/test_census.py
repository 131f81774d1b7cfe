"""The census against a particle-by-particle count of the same states, finite or not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.checks.census import ParticleCensus

AXES = [(1, 0.0, 0.1), (0, 0.0, 0.05)]
BOUND = 2.0


def _by_hand(ids, x, v, force):
    """What the census must say, one particle at a time."""
    order = np.argsort(ids)
    out = {"count": len(ids), "sum_vx_m_s": float(v[:, 0].sum()), "abs_force_sum_n": float(np.abs(force).sum())}
    for arr, name in ((x, "position"), (v, "velocity"), (force, "force")):
        bad = [i for i in order if not np.isfinite(arr[i]).all()]
        out[f"bad_{name}_id"] = int(ids[bad[0]]) if bad else 0
        out[f"bad_{name}_count"] = len(bad)
    for axis, lo, hi in AXES:
        off = [i for i in order if x[i, axis] < lo or x[i, axis] > hi]
        if off:
            out.update(outside_id=int(ids[off[0]]), outside=len(off), outside_axis=axis)
            break
    speeds = [(math.sqrt(float(v[i] @ v[i])), i) for i in range(len(ids)) if np.isfinite(v[i] @ v[i])]
    if speeds:
        top = max(s for s, _ in speeds)
        out["max_speed_m_s"] = top
        out["fastest_id"] = int(ids[min(i for s, i in speeds if s == top)])
        out["above_bound"] = sum(s > BOUND for s, _ in speeds)
    return out


@pytest.mark.parametrize("spoil", ["none", "nan velocity", "inf velocity", "all velocities bad", "nan force",
                                   "outside"])
def test_census_matches_a_count_particle_by_particle(spoil):
    rng = np.random.default_rng(7)
    n = 500
    ids = rng.permutation(n) + 1
    x = np.column_stack([rng.uniform(0, 0.05, n), rng.uniform(0, 0.1, n), np.zeros(n)])
    v = rng.normal(0.0, 1.0, (n, 3))
    force = rng.normal(0.0, 1e-6, (n, 3))
    if spoil == "nan velocity":
        v[[3, 40, 41], 1] = np.nan
    elif spoil == "inf velocity":
        v[5, 0], v[200, 1] = np.inf, -np.inf
    elif spoil == "all velocities bad":
        v[:, 2] = np.nan
    elif spoil == "nan force":
        force[17, 2] = np.nan
    elif spoil == "outside":
        x[[8, 9], 1] = [-0.001, 0.2]
    got = ParticleCensus.of(ids, x, v, AXES, BOUND, force=force)
    want = _by_hand(ids, x, v, force)
    for key, value in want.items():
        if key in ("sum_vx_m_s", "abs_force_sum_n", "max_speed_m_s") and math.isfinite(value):
            assert getattr(got, key) == pytest.approx(value, rel=1e-12), key
        elif isinstance(value, float) and math.isnan(value):
            assert math.isnan(getattr(got, key)), key
        else:
            assert getattr(got, key) == value, key
    if spoil == "all velocities bad":
        assert got.fastest_id == 0 and got.max_speed_m_s == 0.0 and got.above_bound == 0
