"""LEM (§4.1): level 0 near and centred, the last level the whole task; the schedule moves on
only after a full window at the advance rate, and never past the last level."""

import numpy as np

from roboinfant.science.curriculum import (
    HARD_BEARING,
    HARD_DISTANCE,
    LemSchedule,
    draw_starts,
    start_ranges,
)


def test_levels_grow_from_near_and_centred_to_the_whole_task():
    (lo0, hi0), b0 = start_ranges(0, 4)
    (lo3, hi3), b3 = start_ranges(3, 4)
    assert lo0 == lo3 == HARD_DISTANCE[0] and hi0 < hi3 == HARD_DISTANCE[1]
    assert b0 < b3 == HARD_BEARING
    d, b = draw_starts(np.random.default_rng(0), 500, 0, 4)
    assert d.min() >= lo0 and d.max() <= hi0 and np.abs(b).max() <= b0


def test_the_schedule_advances_after_a_full_window_and_stops_at_the_last_level():
    s = LemSchedule(levels=2, advance=0.75, window=4)
    for ok in (True, True, True):
        s.record(ok)
    assert s.level == 0  # the window is not full yet
    s.record(False)
    assert s.level == 1 and not s.recent  # 3 of 4 reached 0.75: the next level, afresh
    for _ in range(8):
        s.record(True)
    assert s.level == 1  # the last level
    slow = LemSchedule(levels=3, advance=0.75, window=4)
    for ok in (True, False, True, False, True, False):
        slow.record(ok)
    assert slow.level == 0
