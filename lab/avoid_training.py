"""Training obstacle tracking (§4.3(b)) in the geometric world: the task the parents set, one
upright obstacle to drive into. Only the trainer imports the simulator; the service does not."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.science.drawing import DRAWING
from roboinfant.world_sim.envs import Obstacle
from roboinfant.world_sim.geometric import GeometricWorld, Observation


@dataclass
class ObstacleTask:
    """Geometric worlds for learning to track (drive into) an obstacle: ``reset`` stands one
    upright obstacle at (distance, bearing); ``observe`` is the obstacle candidate; touching it
    is the reward."""

    world: GeometricWorld
    seed: int = 0
    rng: np.random.Generator = field(init=False)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def reset(self, idx: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
        """Obstacles of random size at (distance, bearing) of robots ``idx``."""
        for i, d, b in zip(np.atleast_1d(idx), np.atleast_1d(distance), np.atleast_1d(bearing),
                           strict=True):
            r = float(self.rng.uniform(0.04, 0.08))
            d = max(float(d), DRAWING.bumper_radius + r + 0.06)  # clear of the bumper
            self.world.place(int(i), None, (Obstacle(d * np.cos(b), d * np.sin(b), r,
                                                     float(self.rng.uniform(0.1, 0.4))),))

    def observe(self) -> Observation:
        """The obstacle candidate: found, box centre x, box width."""
        return self.world.observe_obstacle()

    def touching(self) -> np.ndarray:
        """Touching an obstacle: the obstacle-tracking behaviour's reward."""
        return self.world.colliding.any(axis=1)

    def step(self, actions: np.ndarray) -> None:
        """One frame for every world."""
        self.world.step(actions)
