"""Learning from Easy Missions (§4.1) as the parents run it: start levels from near and centred
to the whole task, and the schedule that moves to a harder level when the robot succeeds often
enough. Pure; the parents in world_sim and the geometric trainer both use it."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

HARD_DISTANCE = (0.32, 0.8)  # the task: the ball anywhere in view, m (touching is at 0.27)
NEAR_DISTANCE = 0.36  # LEM level 0: the ball at most this far
HARD_BEARING = 0.5  # rad either side


def start_ranges(level: int, levels: int, far: float = HARD_DISTANCE[1],
                 wide: float = HARD_BEARING) -> tuple[tuple[float, float], float]:
    """(distance range, bearing half-range) of a LEM level: level 0 is near and centred (the
    target seen large), the last level is the whole task (up to ``far`` m, ``wide`` rad)."""
    f = level / max(levels - 1, 1)
    d_hi = NEAR_DISTANCE + f * (far - NEAR_DISTANCE)
    return (HARD_DISTANCE[0], d_hi), 0.05 + f * (wide - 0.05)


def draw_starts(rng: np.random.Generator, n: int, level: int, levels: int,
                far: float = HARD_DISTANCE[1], wide: float = HARD_BEARING
                ) -> tuple[np.ndarray, np.ndarray]:
    """n start (distance, bearing) pairs of a level of the task (``far``, ``wide``)."""
    (lo, hi), b = start_ranges(level, levels, far, wide)
    return rng.uniform(lo, hi, n), rng.uniform(-b, b, n)


@dataclass
class LemSchedule:
    """Moves to a harder start level when the success over the window reaches ``advance``."""

    levels: int
    advance: float
    window: int
    level: int = 0
    recent: deque = field(default_factory=deque)

    def record(self, success: bool) -> None:
        """Account one finished episode of the current level."""
        self.recent.append(success)
        if len(self.recent) > self.window:
            self.recent.popleft()
        if (self.level < self.levels - 1 and len(self.recent) == self.window
                and np.mean(self.recent) >= self.advance):
            self.level += 1
            self.recent.clear()


