"""Avoidance derived from obstacle tracking and the action categories (§4.3(b))."""

import numpy as np

from roboinfant.learner import avoid


def _coeffs():
    """Four clear groups of (a1, a2): forward, spin left, spin right, backward."""
    rng = np.random.default_rng(0)
    centres = np.array([[0, 10], [-10, 0], [10, 0], [0, -10]], float)
    pts = np.repeat(centres, [7, 6, 6, 6], axis=0) + rng.normal(0, 0.5, (25, 2))
    return pts


def test_four_categories():
    labels = avoid.categories(_coeffs())
    groups = [set(labels[a:b]) for a, b in ((0, 7), (7, 13), (13, 19), (19, 25))]
    assert all(len(g) == 1 for g in groups) and len(set.union(*groups)) == 4
    assert np.array_equal(labels, avoid.categories(_coeffs()))  # deterministic


def test_avoid_picks_the_least_tracking_value_outside_the_trackers_category():
    c = _coeffs()
    labels = avoid.categories(c)
    q = np.full(25, 0.5)
    q[3] = 0.9  # tracking drives forward (category of 0..6)
    q[1] = 0.0  # lowest overall, but in the tracker's own category: not allowed
    q[20] = 0.1  # lowest outside it
    assert avoid.avoid_action(q, labels, c) == 20
    q[15] = 0.1  # a tie: the one farther from the tracking action in (a1, a2) wins
    far = max((15, 20), key=lambda a: np.linalg.norm(c[a] - c[3]))
    assert avoid.avoid_action(q, labels, c) == far
    table = avoid.avoid_table(np.vstack([q, q]), labels, c)
    assert table.tolist() == [far, far]
