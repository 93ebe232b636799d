import numpy as np
import pytest

from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.science import curriculum

CFG = PursuitConfig()


def test_2300_states():
    assert pursuit.N_STATES == 2300 == 92 * 25
    rng = np.random.default_rng(0)
    n = 20000
    found, prev = rng.random(n) < 0.8, rng.random(n) < 0.8
    x, px = rng.uniform(0, 320, n), rng.uniform(0, 320, n)
    size, ps = rng.uniform(25, 80, n), rng.uniform(25, 80, n)
    sit = pursuit.situation(CFG, found, x, size, prev, px, ps, rng.uniform(0, 320, n))
    assert sit.min() >= 0 and sit.max() == 91 and len(np.unique(sit)) == 92
    s = pursuit.state_index(sit, rng.integers(0, 25, n))
    assert s.max() < 2300


def test_situations_by_hand():
    one = lambda v: np.array([v])  # noqa: E731
    # centre, large, approaching (enlarging), no sideways move
    sit = pursuit.situation(CFG, one(True), one(160.0), one(60.0), one(True), one(160.5),
                            one(55.0), one(160.0))
    assert sit[0] == (1 * 3 + 2) * 10 + (1 * 3 + 0)
    # just appeared on the left, small
    sit = pursuit.situation(CFG, one(True), one(20.0), one(30.0), one(False), one(0.0),
                            one(0.0), one(160.0))
    assert sit[0] == (0 * 3 + 0) * 10 + 9
    # lost, last seen on the right
    sit = pursuit.situation(CFG, one(False), one(0.0), one(0.0), one(True), one(300.0),
                            one(40.0), one(300.0))
    assert sit[0] == pursuit.LOST_RIGHT


def test_eq6_update():
    q = np.zeros((pursuit.N_STATES, 25))
    q[7] = [0.0] * 24 + [0.5]
    pursuit.q_update(q, np.array([3]), np.array([2]), np.array([0.0]), np.array([7]),
                     np.array([False]), alpha=0.5, gamma=0.9)
    assert q[3, 2] == pytest.approx(0.5 * 0.9 * 0.5)
    pursuit.q_update(q, np.array([3]), np.array([2]), np.array([1.0]), np.array([7]),
                     np.array([True]), alpha=0.5, gamma=0.9)
    assert q[3, 2] == pytest.approx(0.5 * 0.225 + 0.5 * 1.0)  # terminal: no bootstrap


def test_lem_moves_on_when_success_is_high():
    s = curriculum.LemSchedule(levels=3, advance=0.8, window=10)
    for _ in range(10):
        s.record(True)
    assert s.level == 1
    for _ in range(10):
        s.record(False)
    assert s.level == 1
    (lo, hi), b = curriculum.start_ranges(0, 5)
    assert hi - lo < 0.1 and b < 0.1  # easy: near and centred
    assert curriculum.start_ranges(4, 5) == (curriculum.HARD_DISTANCE, curriculum.HARD_BEARING)


def test_q_update_of_a_batch_equals_one_update_after_another():
    """Eq. (6) over a batch with repeated (s, a) pairs: the same table as updating in order."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        n = int(rng.integers(1, 80))
        q = rng.random((40, 25))
        want = q.copy()
        s, a = rng.integers(0, 5, n), rng.integers(0, 3, n)  # few pairs: many repeats
        r, s2, term = rng.random(n), rng.integers(0, 40, n), rng.random(n) < 0.3
        target = r + 0.9 * np.where(term, 0.0, q[s2].max(axis=1))
        for i in range(n):
            want[s[i], a[i]] = 0.9 * want[s[i], a[i]] + 0.1 * target[i]
        pursuit.q_update(q, s, a, r, s2, term, 0.1, 0.9)
        assert np.array_equal(q, want)
