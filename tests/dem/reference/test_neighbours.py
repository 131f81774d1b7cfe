"""Cell-list neighbour search against brute force, periodic images included."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.dem.reference.neighbours import brute_force_pairs, build_pairs


@pytest.mark.parametrize(
    "lengths, periodic, n, cutoff",
    [
        ((0.01, 0.02), (True, False), 500, 0.0015),
        ((0.01, 0.02), (False, False), 500, 0.0015),
        ((0.004, 0.01), (True, False), 300, 0.0015),  # only 2.7 cutoffs wide: multiple ghosts
        ((0.01, 0.01, 0.005), (True, False, True), 500, 0.0015),
        ((0.01, 0.01, 0.003), (True, False, True), 300, 0.0015),  # thin periodic slab
        ((0.01, 0.01, 0.01), (False, False, False), 500, 0.002),
    ],
)
def test_cell_list_matches_brute_force(lengths, periodic, n, cutoff):
    rng = np.random.default_rng(7)
    L = np.asarray(lengths)
    x = rng.uniform(0.0, 1.0, (L.size, n)) * L[:, None]
    # crowd some points against the faces and corners, where the images matter
    x[:, :40] = np.where(rng.random((L.size, 40)) < 0.5, 1e-9, L[:, None] * (1 - 1e-12))
    fast = build_pairs(x, L, periodic, cutoff)
    slow = brute_force_pairs(x, L, periodic, cutoff)
    assert fast.count == slow.count
    np.testing.assert_array_equal(fast.key, slow.key)
    np.testing.assert_array_equal(fast.i, slow.i)
    np.testing.assert_array_equal(fast.shift, slow.shift)
    assert np.all(fast.i < fast.j)
    if any(periodic):
        assert np.any(fast.shift != 0), "the test should exercise periodic images"


def test_empty_and_single():
    for n in (0, 1):
        x = np.full((2, n), 0.005)
        assert build_pairs(x, (0.01, 0.01), (True, False), 0.001).count == 0


def test_pair_count_scales_linearly():
    """Dense random 2D points: pairs per point stay constant as N grows (no O(N^2) blow-up)."""
    rng = np.random.default_rng(3)
    per = []
    for n in (2000, 20000):
        L = np.array([0.01 * n / 2000, 0.01])
        x = rng.uniform(0, 1, (2, n)) * L[:, None]
        per.append(build_pairs(x, L, (True, False), 5e-4).count / n)
    assert per[1] == pytest.approx(per[0], rel=0.05)
