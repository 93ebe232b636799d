"""Obstacle tracking's training task (§4.3(b)): one upright obstacle stood where asked (never
closer than touching allows), seen as the obstacle candidate, and touching it is the reward."""

import numpy as np

from roboinfant.lab import childhood
from roboinfant.lab.avoid_training import ObstacleTask
from roboinfant.world_sim.geometric import GeometricWorld


def test_an_obstacle_ahead_is_seen_and_driving_at_it_touches_it():
    task = ObstacleTask(GeometricWorld(2, childhood.wheel_table()), seed=0)
    task.reset(np.arange(2), np.array([0.5, 0.5]), np.array([0.0, 2.5]))
    seen = task.observe()
    assert seen.found.tolist() == [True, False]  # ahead in view; behind-left not
    assert abs(seen.x[0] - 160) < 20 and seen.size[0] > 0
    touched = False
    for _ in range(300):
        task.step(np.array([0, 12]))  # the first drives straight on, the second stands still
        touched = touched or bool(task.touching()[0])
        assert not task.touching()[1]
    assert touched
    near = ObstacleTask(GeometricWorld(1, childhood.wheel_table()), seed=1)
    near.reset(np.array([0]), np.array([0.0]), np.array([0.0]))  # asked inside the robot
    assert not near.touching()[0]  # stood just beyond it instead
