"""The five cores composed in one process, no bus: the pixel pipeline for evaluation.

``PixelPursuit`` has the geometric world's interface (reset, observe, touching, step) but renders
every frame and runs the tracker's target routine on it, exactly the cores the services run.
"""

from __future__ import annotations

import numpy as np

from roboinfant.messages import msgs
from roboinfant.science import egomotion
from roboinfant.science.obstacle_memory import MemoryConfig, ObstacleMemory, sighting
from roboinfant.tracker.core import FlowTracker, TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector, load_model
from roboinfant.tracker.step import TrackerStep
from roboinfant.tracker.target import TargetConfig, TargetTracker
from roboinfant.world_sim import envs, physics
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
                           size=np.array([s.size if s.found else 0.0 for s in self.seen]),
                           y=np.array([s.y if s.found else 0.0 for s in self.seen]))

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
    """A factory of geometric worlds placed in ``env``'s rooms, one per seed (or, given a
    grade, in the parents' graded youth rooms of that grade, ``layouts.graded``)."""
    from roboinfant.world_sim import layouts
    from roboinfant.world_sim.geometric import GeometricWorld
    environment = envs.load(env)
    spec = environment.target_spec()
    if spec is None:
        raise ValueError(f"environment {env!r} has no target")

    def make(seeds: list[int], grade: int | None = None) -> GeometricWorld:
        rooms = [layouts.draw(environment, s) if grade is None
                 else layouts.graded(environment, s, grade) for s in seeds]
        slots = max([len(r.obstacles) for r in rooms] + [1])
        world = GeometricWorld(len(seeds), wheel_table, target=spec, noise_px=noise_px,
                               max_obstacles=slots)
        for i, room in enumerate(rooms):
            world.place(i, room.ball, room.obstacles)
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
        self.geometry = egomotion.from_model(model)
        # the tracker service's own step, fed the frames world_sim would publish
        self.steps = [TrackerStep(flow_cfg, detection, expected, self.geometry) for _ in seeds]
        self.detectors = [st.detector for st in self.steps]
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
        step = self.steps[i]
        step(frame)
        self.seen[i], self.cands[i] = step.seen, step.candidates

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
BANDS = ((0.0, 0.4, "<0.4 m"), (0.4, 0.7, "0.4-0.7 m"), (0.7, 99.0, ">0.7 m"))


def detection_study(model: str, seeds: list[int], frames: int = 120, env: str = "obstacles",
                    actions: tuple[int, ...] = (0, 1, 5, 6), hold: int = 8,
                    detection: ObstacleConfig | None = None) -> dict:
    """Window-level precision and recall of obstacle detection (§4.3(a)) through pixels,
    against the renderer's labels (evaluation only): the robot drives seeded cluttered rooms
    with forward actions (``hold`` frames each), an episode ending at its first collision (a
    blocked robot's floor does not move as commanded). A window is on an obstacle when most of
    its reference block shows one; recall is reported by the obstacle's distance band. Also: the
    share of decisions (every 4th frame) with an obstacle in the footprint's path within 0.5 m
    of the bumper whose place the memory holds (within its radius + 0.1 m), and the median
    relative error of the floor sightings' distance against the true centres'."""
    from roboinfant.motor.core import MotorConfig, wheel_velocities
    ocfg = detection or ObstacleConfig()
    motor, flow_cfg = MotorConfig(), TrackerConfig()
    geometry = egomotion.from_model(model)
    errors: list[float] = []
    phantom = 0
    in_path = [0, 0]  # decisions with an obstacle in the footprint's path within 0.5 m: remembered
    tp = fp = 0
    bands = {name: [0, 0] for _, _, name in BANDS}
    rng = np.random.default_rng(seeds[0])
    for seed in seeds:
        world = World(envs.load(env), seed=seed)
        size = (world.camera.height, world.camera.width)
        centers = empty_flow(flow_cfg, *size).centers
        flow_tracker = FlowTracker(flow_cfg)
        det = ObstacleDetector(ocfg, load_model(model, centers, size), centers, size,
                               geometry=geometry)
        unit = world.camera.height_m  # the truth's metres per camera height (evaluation only)
        past: list = []
        action = None
        ys = (det.centers[:, 1] - 3.5).astype(int)
        xs = (det.centers[:, 0] - 3.5).astype(int)
        for k in range(frames):
            img = world.render()
            past.append((world.labels.copy(), world.state.pose.copy()))
            flow = flow_tracker.update(img, 0, k)
            cands = det.update(img, flow.vectors, flow.valid, action if k else None)
            if world.state.colliding.any():
                break
            pose = world.state.pose
            table = world.obstacle_table()
            c, s_ = np.cos(pose[2]), np.sin(pose[2])
            rel = table[:, :2] - pose[:2]
            truth = np.stack([c * rel[:, 0] + s_ * rel[:, 1], -s_ * rel[:, 0] + c * rel[:, 1]], 1)
            for centre in det.sightings[0] * unit:  # each floor sighting against the nearest
                if not len(truth):
                    phantom += 1  # a sighting where no obstacle stands
                    continue
                j = int(np.argmin(np.hypot(*(truth - centre).T)))
                true_range = float(np.hypot(*truth[j]))
                errors.append(abs(float(np.hypot(*centre)) - true_range) / true_range)
            surface = np.hypot(*truth.T) - table[:, 2] - physics.ROBOT_RADIUS
            ahead = (truth[:, 0] > 0) & (np.abs(truth[:, 1]) < physics.ROBOT_RADIUS
                                         + table[:, 2]) & (
                surface < 0.5)
            if k % 4 == 0 and ahead.any() and len(det.ring) == det.ring.maxlen:
                j = int(np.flatnonzero(ahead)[np.argmin(surface[ahead])])
                mem = cands.memory[:, :2] * unit
                in_path[1] += 1
                in_path[0] += int(len(mem) > 0 and np.hypot(*(mem - truth[j]).T).min()
                                  < table[j, 2] + 0.1)
            if len(det.ring) == det.ring.maxlen:
                labels, pose = past[-1 - ocfg.baseline]
                blocks = np.stack([labels[y:y + 8, x:x + 8].ravel() for y, x in zip(ys, xs,
                                                                                     strict=True)])
                on = (blocks >= 0).mean(axis=1) >= 0.5
                tp += int((cands.flagged & on).sum())
                fp += int((cands.flagged & ~on).sum())
                for i in np.flatnonzero(on):
                    ob = np.bincount(blocks[i][blocks[i] >= 0]).argmax()
                    x, y, radius, _ = world.obstacle_table()[ob]
                    dist = np.hypot(x - pose[0], y - pose[1]) - radius
                    name = next(n for lo, hi, n in BANDS if lo <= dist < hi)
                    bands[name][0] += int(cands.flagged[i])
                    bands[name][1] += 1
            if k % hold == 0:
                action = int(rng.choice(actions))
            world.step(*wheel_velocities(motor, action))
    total = sum(v[1] for v in bands.values())
    return {"precision": tp / max(tp + fp, 1), "recall": sum(v[0] for v in bands.values())
            / max(total, 1), "bands": {k: (v[0] / max(v[1], 1), v[1]) for k, v in bands.items()},
            "flagged": tp + fp, "path_found": in_path[0] / max(in_path[1], 1),
            "path_decisions": in_path[1],
            "floor_error": float(np.median(errors)) if errors else float("nan"),
            "sightings": len(errors), "phantom_sightings": phantom}


def sensor_calibration(model: str, policy, seeds: list[int], wheel_table: np.ndarray,
                       decisions: int = 60, env: str = "youth") -> dict:
    """How the pixel pipeline's obstacle detection reports the nearest obstacle, against its
    true image box (evaluation only), while pursuing in seeded rooms: per band of true box
    width, how often a candidate is found and the median reported width (the numbers behind
    ``geometric.ObstacleSensor``)."""
    from roboinfant.learner import pursuit
    world = PixelYouth(seeds, wheel_table, env, model)
    trk = pursuit.Tracker(len(seeds), policy.pursuit_cfg.width)
    rng = np.random.default_rng(seeds[0])
    pairs = []
    for _ in range(decisions):
        ob = world.observe()
        a = pursuit.greedy(policy.q_pursuit, trk.state(policy.pursuit_cfg, ob.found, ob.x,
                                                       ob.size), rng)
        for _ in range(policy.pursuit_cfg.frames_per_action):
            world.step(a)
        trk.prev_action = a
        for i, w in enumerate(world.worlds):
            boxes, seen = w.obstacle_boxes()
            if w.state.collisions or not seen.any():
                continue  # a blocked robot's floor does not move as commanded
            true_w = float(np.where(seen, boxes[:, 2], -1).max())
            c = world.cands[i]
            pairs.append((true_w, float(c.boxes[0][2]) if len(c.boxes) else 0.0))
    p = np.array(pairs).reshape(-1, 2)
    out = {}
    for lo, hi in ((0, 60), (60, 90), (90, 120), (120, 1e9)):
        sel = (p[:, 0] >= lo) & (p[:, 0] < hi)
        found = sel & (p[:, 1] > 0)
        out[f"{lo}-{hi if hi < 1e9 else 'inf'}"] = (
            int(sel.sum()), float(found.sum() / max(sel.sum(), 1)),
            float(np.median(p[found, 1] / p[found, 0])) if found.any() else 0.0,
            float(np.median(p[found, 1])) if found.any() else 0.0)
    return out


class GeometricYouth:
    """A placed geometric world and each robot's obstacle memory: what the tracker's detection
    would report of every obstacle in view (its floor centre and radius from where it meets the
    floor, through the robot's own ``FloorGeometry``; missed at the sensor's rate, none cut off
    at the image side), carried by odometry between sightings."""

    def __init__(self, world, geometry, memory=None, noise_px: float = 1.5,
                 seed: int = 0) -> None:
        self.world, self.geometry, self.n = world, geometry, world.n
        self.memories = [ObstacleMemory(memory or MemoryConfig(), geometry)
                         for _ in range(world.n)]
        self.noise_px = noise_px
        self.rng = np.random.default_rng([seed, 0x5EE])
        self._sight()

    def __getattr__(self, name: str):
        return getattr(self.world, name)

    def _sight(self) -> None:
        wd = self.world
        m = wd.obs_r.shape[1]
        ang = physics.SILHOUETTE_ANGLES
        oxy = wd.obstacle_xy()
        rim = np.stack([oxy[..., 0, None] + wd.obs_r[..., None] * np.cos(ang),
                        oxy[..., 1, None] + wd.obs_r[..., None] * np.sin(ang),
                        np.zeros((self.n, m, len(ang)))], axis=-1)
        uv, z = physics.project(wd.camera, wd.pose, rim.reshape(self.n, -1, 3))
        uv, z = uv.reshape(self.n, m, len(ang), 2), z.reshape(self.n, m, len(ang))
        w, h = wd.camera.width, wd.camera.height
        for i, mem in enumerate(self.memories):
            cs, rs = [], []
            for k in np.flatnonzero(wd.obs_active[i]):
                u, v = uv[i, k, :, 0], uv[i, k, :, 1]
                if (z[i, k] <= 0.02).any() or u.min() < 0 or u.max() > w - 1 or v.max() > h - 1 \
                        or v.max() < 0 or self.rng.random() < wd.sensor.miss:
                    continue  # its base not wholly in view (its centre unknown), or missed
                e = self.rng.normal(0, self.noise_px, 3)
                box = np.array([u.min() + e[0], 0.0, u.max() - u.min() + e[1], 0.0])
                c, r = sighting(self.geometry, box, float(v.max()) + e[2])
                cs.append(c)
                rs.append(r)
            mem.see(np.array(cs).reshape(-1, 2), np.array(rs))

    def memory(self, i: int) -> np.ndarray:
        """Robot ``i``'s remembered obstacles (m, 4)."""
        return self.memories[i].table()

    def motion(self, i: int) -> np.ndarray:
        """Robot ``i``'s odometry motion now (tau, rho)."""
        return self.memories[i].motion

    def step(self, actions: np.ndarray) -> np.ndarray:
        """One frame: the world, then each robot's odometry and sightings."""
        onset = self.world.step(actions)
        for i, mem in enumerate(self.memories):
            mem.step(int(actions[i]))
        self._sight()
        return onset
