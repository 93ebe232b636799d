"""The parents (§4.1): Learning from Easy Missions is the environment's doing. They choose each
episode's start for the current level (the ball in view, near and centred first, the whole task
later), watch whether the robot reached the ball, and move to a harder level when it succeeds
often enough. world_sim asks them when a ResetRequest says ``parents``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roboinfant.science.curriculum import LemSchedule, draw_starts
from roboinfant.world_sim import physics
from roboinfant.world_sim.camera import Camera


@dataclass
class Parents:
    """The curriculum of one robot: ``lem`` (easy starts first) or the whole task throughout."""

    camera: Camera
    radius: float  # the ball's
    lem: bool = True
    levels: int = 5
    advance: float = 0.8
    window: int = 20
    seed: int = 0
    schedule: LemSchedule = field(init=False)

    def __post_init__(self) -> None:
        self.schedule = LemSchedule(self.levels, self.advance, self.window,
                                    level=0 if self.lem else self.levels - 1)
        self.rng = np.random.default_rng([self.seed, 0x9A7E])

    @property
    def level(self) -> int:
        """The current start level (0: easiest)."""
        return self.schedule.level

    def start(self) -> tuple[float, float]:
        """A (distance, bearing) of the ball from a robot at the origin facing +x, drawn for
        the current level, with the whole ball in view."""
        for _ in range(1000):
            d, b = (float(v[0]) for v in draw_starts(self.rng, 1, self.level, self.levels))
            centre = np.array([[d * math.cos(b), d * math.sin(b)]])
            *_, visible = physics.ball_image(self.camera, np.zeros((1, 3)), centre,
                                             self.radius)
            if visible[0]:
                return d, b
        raise ValueError(f"no start of level {self.level} shows the ball")

    def ended(self, success: bool) -> None:
        """An episode the parents started has ended: reached the ball or not."""
        self.schedule.record(success)
