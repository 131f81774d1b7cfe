"""Generalized collision stress and collision frequency on hand-built contacts."""

from __future__ import annotations

import numpy as np

from orchestrator.stats.collisions import collision_level_sums, contact_counts, generalized_collision_stress

from .synth import D, contacts

H = 0.010  # the level
A = 0.02 * D


def test_selection_criterion_and_sign():
    p1, p2, f1 = [], [], []
    # 1: straddles h, both within d; particle 1 below, force on 1 = +2e-6 -> counts +2e-6
    p1.append((0.001, H - 0.3 * D, 0)); p2.append((0.0012, H + 0.6 * D, 0)); f1.append((2e-6, 1e-6, 0))
    # 2: straddles h, both within d; particle 1 ABOVE, force on 1 = +3e-6 -> lower gets -3e-6
    p1.append((0.005, H + 0.2 * D, 0)); p2.append((0.005, H - 0.7 * D, 0)); f1.append((3e-6, 0, 0))
    # 3: straddles h but the upper particle is 1.2 d above h -> excluded
    p1.append((0.008, H - 0.1 * D, 0)); p2.append((0.008, H + 1.2 * D, 0)); f1.append((5e-6, 0, 0))
    # 4: both below h -> excluded
    p1.append((0.012, H - 0.9 * D, 0)); p2.append((0.0123, H - 0.2 * D, 0)); f1.append((7e-6, 0, 0))
    # 5: both above h -> excluded
    p1.append((0.015, H + 0.1 * D, 0)); p2.append((0.015, H + 0.8 * D, 0)); f1.append((11e-6, 0, 0))
    # 6: a centre exactly on h does not straddle -> excluded
    p1.append((0.018, H, 0)); p2.append((0.018, H + 0.5 * D, 0)); f1.append((13e-6, 0, 0))
    c = contacts(0, p1, p2, f1)
    f, n = collision_level_sums(c, np.array([H]), D)
    assert n[0] == 2
    np.testing.assert_allclose(f[0], 2e-6 - 3e-6)
    np.testing.assert_allclose(generalized_collision_stress(c, np.array([H]), D, A), (2e-6 - 3e-6) / A)


def test_levels_see_each_contact_in_its_own_interval():
    # one contact, lower at 5 mm, upper 0.9 d above it, force on lower +1e-6 N
    c = contacts(0, [(0.001, 0.005, 0)], [(0.001, 0.005 + 0.9 * D, 0)], [(1e-6, 0, 0)])
    levels = np.linspace(0.004, 0.007, 301)
    f, n = collision_level_sums(c, levels, D)
    inside = (levels > 0.005) & (levels < 0.005 + 0.9 * D)
    np.testing.assert_array_equal(n, inside.astype(float))
    np.testing.assert_allclose(f, np.where(inside, 1e-6, 0.0))
    # a pair 1.5 d apart straddles h only where both are within d: (y_hi - d, y_lo + d)
    c2 = contacts(0, [(0.001, 0.005, 0)], [(0.001, 0.005 + 1.5 * D, 0)], [(1e-6, 0, 0)])
    f2, n2 = collision_level_sums(c2, levels, D)
    inside2 = (levels > 0.005 + 0.5 * D) & (levels < 0.005 + D)
    np.testing.assert_array_equal(n2, inside2.astype(float))


def test_collision_frequency_counts_midpoints():
    c = contacts(0, [(0, 0.001, 0), (0, 0.0031, 0), (0, 0.0049, 0)],
                 [(0, 0.0013, 0), (0, 0.0033, 0), (0, 0.0052, 0)], np.zeros((3, 3)))
    counts = contact_counts(c, np.array([0.0, 0.002, 0.004, 0.006]))
    np.testing.assert_array_equal(counts, [1, 1, 1])


def test_no_contacts():
    c = contacts(0, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    f, n = collision_level_sums(c, np.array([0.001, 0.002]), D)
    assert f.tolist() == [0, 0] and n.tolist() == [0, 0]


def test_contacts_inside_the_fixed_surface_are_not_the_beds():
    """Frozen-frozen pairs are the fixed bottom; a mobile grain on a frozen one is the bed's."""
    from orchestrator.output.contacts import ContactFrame
    from orchestrator.stats.collisions import without_fixed_pairs

    p1 = np.array([(0.001, H - 0.3 * D, 0), (0.004, H - 0.2 * D, 0), (0.007, H - 0.4 * D, 0)])
    p2 = np.array([(0.001, H + 0.6 * D, 0), (0.004, H + 0.5 * D, 0), (0.007, H + 0.3 * D, 0)])
    f1 = np.array([(2e-6, 0, 0), (3e-6, 0, 0), (5e-6, 0, 0)])
    ids1, ids2 = np.array([7, 900, 901]), np.array([902, 8, 903])  # 900-903 frozen
    c = ContactFrame(0, p1, p2, ids1, ids2, np.zeros(3, dtype=bool), f1)
    kept = without_fixed_pairs(c, np.arange(900, 910))
    assert kept.count == 2 and list(kept.id1) == [7, 900] and list(kept.id2) == [902, 8]
    f, n = collision_level_sums(kept, np.array([H]), D)
    assert n[0] == 2 and np.isclose(f[0], 5e-6)
    assert without_fixed_pairs(c, np.array([], dtype=int)) is c


def test_the_coordination_number_counts_contacts_per_mobile_grain():
    """Two mobile grains touching count for both; a mobile grain on a frozen one counts once; two
    frozen grains touching are the fixed layer, not the bed's contacts."""
    from orchestrator.output.contacts import ContactFrame
    from orchestrator.stats.collisions import without_fixed_pairs
    from orchestrator.run.summary import contacts_with_fixed, coordination_number

    p = np.zeros((3, 3))
    ids1, ids2 = np.array([1, 2, 900]), np.array([2, 901, 902])  # 900-902 frozen
    c = ContactFrame(0, p, p, ids1, ids2, np.zeros(3, dtype=bool), p)
    kept = without_fixed_pairs(c, np.arange(900, 903))
    with_fixed = contacts_with_fixed(kept, np.arange(900, 903))
    assert (kept.count, with_fixed) == (2, 1)
    assert coordination_number(kept.count, 3, with_fixed) == (2 * 1 + 1) / 3
    assert coordination_number(4, 4) == 2.0
