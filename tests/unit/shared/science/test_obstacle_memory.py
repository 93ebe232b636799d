"""The obstacle memory: places carried by the robot's own learned motion, sightings matched."""

import numpy as np
import pytest

from roboinfant.science import egomotion
from roboinfant.science.obstacle_memory import MemoryConfig, ObstacleMemory, sighting


@pytest.fixture(scope="module")
def geometry(sensorimotor_file):
    return egomotion.from_model(sensorimotor_file)


def test_a_remembered_obstacle_is_carried_past_the_view_and_forgotten_behind(geometry):
    mem = ObstacleMemory(MemoryConfig(lag_gain=1.0), geometry)
    mem.see(np.array([[2.0, 0.5]]), np.array([0.2]))
    for _ in range(120):  # quick forward, straight: it comes beside the robot
        mem.step(0)
    x, y, r, age = mem.table()[0]
    assert x == pytest.approx(2.0 - 120 * geometry.tau[0], abs=0.05)
    assert abs(y - 0.5) < 0.1 and age == 120 and r == pytest.approx(0.2)
    _, v = geometry.project(np.array(x), np.array(y))
    assert not v < 240  # out of the view (below the image, or behind the camera)
    for _ in range(200):
        mem.step(0)
    assert len(mem.table()) == 0  # far behind: forgotten


def test_a_turn_moves_remembered_places_round_the_robot(geometry):
    mem = ObstacleMemory(MemoryConfig(lag_gain=1.0), geometry)
    mem.see(np.array([[2.0, 0.0]]), np.array([0.2]))
    spin = int(np.argmax(geometry.rho))  # the quickest left turn
    turned = 0.0
    for _ in range(20):
        mem.step(spin)
        turned += geometry.rho[spin]
    x, y = mem.table()[0][:2]
    assert np.arctan2(y, x) == pytest.approx(-turned, abs=0.1)  # now to the right


def test_sightings_update_the_nearest_and_new_ones_are_added(geometry):
    mem = ObstacleMemory(MemoryConfig(), geometry)
    mem.see(np.array([[2.0, 0.5], [3.0, -1.0]]), np.array([0.2, 0.2]))
    for _ in range(5):
        mem.step(12)  # standing still
    mem.see(np.array([[2.1, 0.5], [1.0, 2.0], [np.nan, 0.0]]), np.array([0.2, 0.1, 0.1]))
    t = mem.table()
    assert len(t) == 3  # one matched, one new, the NaN one ignored
    assert t[0, 0] == pytest.approx(2.05, abs=1e-3) and t[0, 3] == 0 and t[1, 3] == 5


def test_a_sighting_reads_where_the_box_meets_the_floor(geometry):
    # a box whose base row and centre column show a floor point 2 camera heights ahead
    u, v = geometry.project(np.array(2.0), np.array(0.0))
    c, r = sighting(geometry, np.array([float(u) - 20, float(v) - 60, 40.0, 60.0]))
    assert c[1] == pytest.approx(0.0, abs=0.02) and 2.0 < c[0] < 2.0 + 2 * r + 0.01
    assert 0.05 < r < 0.6
