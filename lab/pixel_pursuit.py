"""The pursuit pipeline through pixels in one process, no bus: ``PixelPursuit`` has the
geometric world's interface (reset, observe, touching, step) but renders every frame and runs
the tracker's target routine on it, exactly the cores the services run."""

from __future__ import annotations

import numpy as np

from roboinfant.tracker.target import TargetConfig, TargetTracker
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
from roboinfant.world_sim.geometric import Observation


class PixelPursuit:
    """n pixel worlds with a target tracker each; the operator selects the target at reset."""

    def __init__(self, n: int, wheel_table: np.ndarray, env: str = "target", seed: int = 0,
                 tracker: TargetConfig | None = None) -> None:
        self.wheel_table = wheel_table
        environment = envs.load(env)
        if environment.target == "none":
            raise ValueError(f"environment {env!r} has no target")
        self.worlds = [World(environment, seed=seed + i) for i in range(n)]
        self.trackers = [TargetTracker(tracker or TargetConfig()) for _ in range(n)]
        self.seen = [None] * n
        self.n = n
        # the target routine's view (x, y, size) of each contact frame the ball was seen in:
        # what the bumper's reach is learned from (science.reach)
        self.contacts: list[tuple[float, float, float]] = []

    def reset(self, idx: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
        """Restart worlds ``idx``: robot at the origin, ball at (distance, bearing); the
        operator hands the tracker the ball's image box (as the paper's human operator did)."""
        for i, d, b in zip(np.atleast_1d(idx), np.atleast_1d(distance), np.atleast_1d(bearing),
                           strict=True):
            w = self.worlds[i]
            w.reset((0.0, 0.0, 0.0), (float(d * np.cos(b)), float(d * np.sin(b))))
            img = w.render()
            u, v, dia, _ = w.target_image()
            self.trackers[i].select(img, (u - dia / 2, v - dia / 2, dia, dia))
            self.seen[i] = self.trackers[i].update(img)

    def observe(self) -> Observation:
        """The tracker's view: found, x, size."""
        return Observation(found=np.array([s.found for s in self.seen]),
                           x=np.array([s.x if s.found else 0.0 for s in self.seen]),
                           size=np.array([s.size if s.found else 0.0 for s in self.seen]),
                           y=np.array([s.y if s.found else 0.0 for s in self.seen]))

    def touching(self) -> np.ndarray:
        """Contact per world (the sim's contact sensor)."""
        return np.array([w.state.touched for w in self.worlds])

    def step(self, actions: np.ndarray) -> None:
        """One frame everywhere: the motor map, the world step, render, track."""
        for i, w in enumerate(self.worlds):
            before = w.state.touched
            w.step(*self.wheel_table[int(actions[i])])
            seen = self.seen[i] = self.trackers[i].update(w.render())
            if w.state.touched and not before and seen.found:
                self.contacts.append((float(seen.x), float(seen.y), float(seen.size)))
