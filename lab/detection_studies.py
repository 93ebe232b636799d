"""Studies of obstacle detection through pixels against the renderer's labels (evaluation
only): window precision and recall, the memory's hold of what is in the path, the floor
sightings' error (``detection_study``), and the detector's reports of the nearest obstacle
while pursuing (``sensor_calibration``, the numbers behind ``geometric.ObstacleSensor``)."""

from __future__ import annotations

import numpy as np

from roboinfant.lab.pixel_youth import PixelYouth
from roboinfant.messages import msgs
from roboinfant.science import egomotion
from roboinfant.tracker.core import TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, detection_centers, load_model
from roboinfant.tracker.step import TrackerStep
from roboinfant.world_sim import envs, physics
from roboinfant.world_sim.core import World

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
    relative error of the floor sightings' distance against the true centres'. It runs the
    tracker service's own step and reads what the step publishes (tracker/obstacles: its
    flagged windows, floor sightings and memory), as a subscriber would."""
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
        step = TrackerStep(flow_cfg, ocfg, load_model(model, centers, size), geometry)
        windows = detection_centers(ocfg, size)
        index = {(float(x), float(y)): i for i, (x, y) in enumerate(windows.astype(np.float32))}
        unit = world.camera.height_m  # the truth's metres per camera height (evaluation only)
        past: list = []
        action = None
        ys = (windows[:, 1] - 3.5).astype(int)
        xs = (windows[:, 0] - 3.5).astype(int)
        for k in range(frames):
            img = world.render()
            past.append((world.labels.copy(), world.state.pose.copy()))
            cands = step(msgs.Frame(t=float(world.state.t), seq=0, frame_seq=k, episode=0,
                                    image=img, action=-1 if action is None or not k else action,
                                    held=False, pointed=False, box=NO_BOX, contact=False,
                                    collision=False)).obstacles
            assert cands is not None  # a model was given: the step detects
            flagged = np.zeros(len(windows), bool)
            flagged[[index[(float(x), float(y))] for x, y in cands.windows]] = True
            baseline = k + 1 >= ocfg.baseline + 1  # the detector has its baseline's frames
            if world.state.colliding.any():
                break
            pose = world.state.pose
            table = world.obstacle_table()
            c, s_ = np.cos(pose[2]), np.sin(pose[2])
            rel = table[:, :2] - pose[:2]
            truth = np.stack([c * rel[:, 0] + s_ * rel[:, 1], -s_ * rel[:, 0] + c * rel[:, 1]], 1)
            for centre in cands.sighted[:, :2] * unit:  # each sighting against the nearest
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
            if k % 4 == 0 and ahead.any() and baseline:
                j = int(np.flatnonzero(ahead)[np.argmin(surface[ahead])])
                mem = cands.memory[:, :2] * unit
                in_path[1] += 1
                in_path[0] += int(len(mem) > 0 and np.hypot(*(mem - truth[j]).T).min()
                                  < table[j, 2] + 0.1)
            if baseline:
                labels, pose = past[-1 - ocfg.baseline]
                blocks = np.stack([labels[y:y + 8, x:x + 8].ravel() for y, x in zip(ys, xs,
                                                                                     strict=True)])
                on = (blocks >= 0).mean(axis=1) >= 0.5
                tp += int((flagged & on).sum())
                fp += int((flagged & ~on).sum())
                for i in np.flatnonzero(on):
                    ob = np.bincount(blocks[i][blocks[i] >= 0]).argmax()
                    x, y, radius, _ = world.obstacle_table()[ob]
                    dist = np.hypot(x - pose[0], y - pose[1]) - radius
                    name = next(n for lo, hi, n in BANDS if lo <= dist < hi)
                    bands[name][0] += int(flagged[i])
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
