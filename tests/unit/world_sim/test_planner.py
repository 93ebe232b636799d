"""The room-knowing yardstick (`eval youth --planner`) is itself sound: it reaches the ball
without a collision in nearly every youth room, and counts as youth.run counts (a success is a
contact with no collision, frames to it within the limit)."""

import numpy as np

from roboinfant.lab.geometric_youth import geometric_youth
from roboinfant.world_sim import planner


def test_the_planner_solves_the_youth_rooms_it_is_the_yardstick_for():
    rooms = geometric_youth("youth")
    ok, hit, frames = planner.run(rooms(list(range(100, 112))), 600, 4)
    assert ok.mean() >= 0.9 and not (ok & hit).any()  # a success has no collision
    assert (frames[ok] > 0).all() and (frames <= 600).all()
    free = rooms(list(range(100, 104)))
    free.obs_active[:] = False  # the same rooms without their obstacles: the ball straight on
    ok2, hit2, frames2 = planner.run(free, 600, 4)
    assert ok2.all() and not hit2.any()
    assert np.median(frames2) <= np.median(frames[ok])  # no detour to make
