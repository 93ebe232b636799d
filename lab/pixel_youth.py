"""The youth pipeline through pixels in one process, no bus: world_sim's renderer and the
tracker's own step, read through the messages it publishes."""

from __future__ import annotations

import numpy as np

from roboinfant.messages import msgs
from roboinfant.science import egomotion
from roboinfant.tracker.core import TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, load_model
from roboinfant.tracker.step import TrackerStep
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
from roboinfant.world_sim.geometric import Observation


class PixelYouth:
    """The youth pipeline through pixels, one world per seeded room: world_sim's renderer, the
    tracker's flow, target routine and obstacle detection (§4.3(a)), the same cores as the
    services; the interface of the geometric world that ``youth.run`` drives."""

    def __init__(self, seeds: list[int], wheel_table: np.ndarray, env: str, model: str,
                 detection: ObstacleConfig | None = None) -> None:
        environment = envs.load(env)
        if environment.target == "none":
            raise ValueError(f"environment {env!r} has no target")
        self.n, self.wheel_table = len(seeds), wheel_table
        self.worlds = [World(environment, seed=s) for s in seeds]
        flow_cfg = TrackerConfig()
        size = (self.worlds[0].camera.height, self.worlds[0].camera.width)
        centers = empty_flow(flow_cfg, *size).centers
        expected = load_model(model, centers, size)
        self.geometry = egomotion.from_model(model)
        # the tracker service's own step, fed the frames world_sim would publish
        self.steps = [TrackerStep(flow_cfg, detection, expected, self.geometry) for _ in seeds]
        self.seen: list = [None] * self.n
        self.cands: list = [None] * self.n
        self.images: list = [None] * self.n  # the last frame of each world
        self.last_action: list[int | None] = [None] * self.n
        self.frames = [0] * self.n  # each world's frames so far
        for i, w in enumerate(self.worlds):
            u, v, d, shown = w.target_image()
            box = np.array([u - d / 2, v - d / 2, d, d], np.float32) if shown else NO_BOX
            self._see(i, w.render(), box)  # frame 0: the operator points

    def _see(self, i: int, img: np.ndarray, box: np.ndarray | None = None) -> None:
        self.images[i] = img
        a = self.last_action[i]
        frame = msgs.Frame(t=float(self.worlds[i].state.t), seq=0, frame_seq=self.frames[i],
                           episode=0, image=img, action=-1 if a is None else a, held=False,
                           pointed=box is not None, box=NO_BOX if box is None else box,
                           contact=False, collision=False)
        self.frames[i] += 1
        out = self.steps[i](frame)  # what the step publishes: tracker/target, tracker/obstacles
        self.seen[i], self.cands[i] = out.target, out.obstacles

    def observe(self) -> Observation:
        """The target routine's view: found, x, size."""
        return Observation(found=np.array([s.found for s in self.seen]),
                           x=np.array([s.x if s.found else 0.0 for s in self.seen]),
                           size=np.array([s.size if s.found else 0.0 for s in self.seen]),
                           y=np.array([s.y if s.found else 0.0 for s in self.seen]))

    def observe_obstacle(self) -> Observation:
        """The largest obstacle candidate: found, box centre x, box width."""
        found = np.array([len(c.boxes) > 0 for c in self.cands])
        boxes = np.array([c.boxes[0] if len(c.boxes) else np.zeros(4) for c in self.cands])
        return Observation(found=found, x=np.where(found, boxes[:, 0] + boxes[:, 2] / 2, 0.0),
                           size=np.where(found, boxes[:, 2], 0.0))

    def touching(self) -> np.ndarray:
        """Contact with the ball per world."""
        return np.array([w.state.touched for w in self.worlds])

    def memory(self, i: int) -> np.ndarray:
        """World ``i``'s tracker's remembered obstacles (m, 4)."""
        return self.cands[i].memory

    def motion(self, i: int) -> np.ndarray:
        """World ``i``'s tracker's odometry motion now (tau, rho), as its stream says it."""
        return self.cands[i].motion

    def pose_of(self, i: int) -> np.ndarray:
        """World ``i``'s true pose (for top views)."""
        return self.worlds[i].state.pose

    def step(self, actions: np.ndarray) -> np.ndarray:
        """One frame everywhere: the motor map, the world step, render, flow, track, detect;
        which worlds began a collision."""
        onset = np.zeros(self.n, bool)
        for i, w in enumerate(self.worlds):
            before = w.state.collisions
            a = int(actions[i])
            w.step(*self.wheel_table[a])
            onset[i] = w.state.collisions > before
            self.last_action[i] = a
            self._see(i, w.render())
        return onset


NO_BOX = np.zeros(0, np.float32)
