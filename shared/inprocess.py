"""The five cores composed in one process, no bus: the pixel pipeline for evaluation.

``PixelPursuit`` has the geometric world's interface (reset, observe, touching, step) but renders
every frame and runs the tracker's target routine on it, exactly the cores the services run.
"""

from __future__ import annotations

import numpy as np

from roboinfant.tracker.core import FlowTracker, TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector, load_model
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
                           size=np.array([s.size if s.found else 0.0 for s in self.seen]))

    def touching(self) -> np.ndarray:
        """Contact per world (the sim's contact sensor)."""
        return np.array([w.state.touched for w in self.worlds])

    def step(self, actions: np.ndarray) -> None:
        """One frame everywhere: the motor map, the world step, render, track."""
        for i, w in enumerate(self.worlds):
            w.step(*self.wheel_table[int(actions[i])])
            self.seen[i] = self.trackers[i].update(w.render())


def babble_model(frames: int = 3000, seed: int = 0, env: str = "empty", hold: int = 15,
                 tracker: TrackerConfig | None = None):
    """Babyhood in one process (§3): random wandering through world_sim's renderer and the
    tracker's flow routine, each flow paired with the action for the frame before it, then
    the LMedS averages and the SVD (the same cores as the bus and ``babyhood fit``). Returns
    (Sensorimotor, window centres, grid shape)."""
    from roboinfant.learner import babyhood
    from roboinfant.learner.babble import Babbler
    from roboinfant.motor.core import MotorConfig, wheel_velocities
    cfg = tracker or TrackerConfig()
    world = World(envs.load(env), seed=seed)
    flow_tracker = FlowTracker(cfg)
    babbler = Babbler(hold=hold, seed=seed)
    motor = MotorConfig()
    seqs, vecs, valid, acts = [], [], [], []
    centers = None
    for k in range(frames):
        flow = flow_tracker.update(world.render(), 0, k)
        centers = flow.centers
        seqs.append(k)
        vecs.append(flow.vectors.reshape(-1, 2))
        valid.append(flow.valid.reshape(-1))
        a = babbler.next_action()
        acts.append(a)
        world.step(*wheel_velocities(motor, a))
    seq = np.array(seqs)
    pairs = babyhood.pair_flows(seq, np.array(vecs), np.array(valid), seq, np.array(acts))
    return babyhood.fit(pairs), centers, (cfg.rows, cfg.cols)


def geometric_youth(env: str, wheel_table: np.ndarray, noise_px: float = 0.0):
    """A factory of geometric worlds placed in ``env``'s rooms, one per seed."""
    from roboinfant.world_sim import layouts
    from roboinfant.world_sim.geometric import GeometricWorld
    environment = envs.load(env)
    spec = environment.target_spec()
    if spec is None:
        raise ValueError(f"environment {env!r} has no target")

    def make(seeds: list[int]) -> GeometricWorld:
        world = GeometricWorld(len(seeds), wheel_table, target=spec, noise_px=noise_px)
        for i, s in enumerate(seeds):
            lay = layouts.draw(environment, s)
            world.place(i, lay.ball, lay.obstacles)
        return world
    return make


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
        self.flows = [FlowTracker(flow_cfg) for _ in seeds]
        self.detectors = [ObstacleDetector(detection or ObstacleConfig(), expected, centers, size)
                          for _ in seeds]
        self.targets = [TargetTracker(TargetConfig()) for _ in seeds]
        self.seen: list = [None] * self.n
        self.cands: list = [None] * self.n
        self.last_action: list[int | None] = [None] * self.n
        for i, w in enumerate(self.worlds):
            img = w.render()
            u, v, d, _ = w.target_image()
            self.targets[i].select(img, (u - d / 2, v - d / 2, d, d))  # the operator points
            self._see(i, img)

    def _see(self, i: int, img: np.ndarray) -> None:
        flow = self.flows[i].update(img, 0)
        seen = self.seen[i] = self.targets[i].update(img)
        box = ((seen.x - seen.size / 2, seen.y - seen.size / 2, seen.size, seen.size)
               if seen.found else None)
        action = self.last_action[i] if flow.valid.any() else None
        self.cands[i] = self.detectors[i].update(img, flow.vectors, flow.valid, action, box)

    def observe(self) -> Observation:
        """The target routine's view: found, x, size."""
        return Observation(found=np.array([s.found for s in self.seen]),
                           x=np.array([s.x if s.found else 0.0 for s in self.seen]),
                           size=np.array([s.size if s.found else 0.0 for s in self.seen]))

    def observe_obstacle(self) -> Observation:
        """The largest obstacle candidate: found, box centre x, box width."""
        found = np.array([len(c.boxes) > 0 for c in self.cands])
        boxes = np.array([c.boxes[0] if len(c.boxes) else np.zeros(4) for c in self.cands])
        return Observation(found=found, x=np.where(found, boxes[:, 0] + boxes[:, 2] / 2, 0.0),
                           size=np.where(found, boxes[:, 2], 0.0))

    def touching(self) -> np.ndarray:
        """Contact with the ball per world."""
        return np.array([w.state.touched for w in self.worlds])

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
