"""The paper's computer simulation (§4.2.3): a vectorised geometric world, no pixels.

E robots at once under the same ``physics`` as the pixel world (eq. (1), motor lag, the ball's and
the obstacles' motion, projection, contact, collision). Each step gives what the tracker would
report: the ball (found, image x, apparent size, hidden behind a nearer obstacle or not) and the
obstacles' image boxes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.science.actions import STOP_ACTION
from roboinfant.world_sim import physics
from roboinfant.world_sim.ball import TargetSpec
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.envs import Obstacle
from roboinfant.world_sim.physics import TrueParams, motor_lag, pws_velocity

MAX_OBSTACLES = 8  # slots per world by default (more cost more; ``place`` needs enough)


@dataclass(frozen=True)
class ObstacleSensor:
    """How the tracker's flow-difference detection reports an obstacle whose true image box is
    w px wide: found with probability ``1 - miss`` per decision, its box ``gain * w`` wide, at
    most ``cap`` (it flags the obstacle's upper, faster-moving part, not its rims). Measured
    through pixels by ``roboinfant.lab.detection_studies.sensor_calibration``; gain 1, cap inf,
    miss 0 is the truth."""

    gain: float = 0.7
    cap: float = 80.0
    miss: float = 0.12


@dataclass(frozen=True)
class WorldBody:
    """What a geometric world moves and sees by: each action's wheel speeds (25, 2) rad/s, the
    wheels and motors eq. (1) and the lag take, and the camera; ``source`` says whose they are
    (a room's true body, or the robot's model of itself: ``lab.self_model``)."""

    wheel_table: np.ndarray
    params: TrueParams
    camera: Camera
    source: str

    @classmethod
    def truth(cls, body, wheel_table: np.ndarray, where: str) -> WorldBody:
        """The body world_sim renders and moves (``world_sim.body.Body``), as it moves by the
        motor's ``wheel_table``: an evaluation's world and the planner's, never a trainer's."""
        return cls(np.asarray(wheel_table, float), body.params(), body.camera(),
                   f"the true body of {where}")

    def world(self, n: int, **kw) -> GeometricWorld:
        """``n`` geometric worlds that move and see by this body (``kw``: the world's other
        fields)."""
        return GeometricWorld(n, self.wheel_table, params=self.params, camera=self.camera, **kw)


@dataclass
class Observation:
    """What a routine sees per robot: found, x (px), size (px), and y (px, the centre's row;
    0 where the routine does not say)."""

    found: np.ndarray
    x: np.ndarray
    size: np.ndarray
    y: np.ndarray | None = None


@dataclass
class GeometricWorld:
    """E worlds stepping together; seeded."""

    n: int
    wheel_table: np.ndarray  # (25, 2) omega_r, omega_l per action (the motor's map)
    target: TargetSpec = field(default_factory=TargetSpec)
    params: TrueParams = field(default_factory=TrueParams)
    camera: Camera = field(default_factory=Camera)
    dt: float = 1.0 / 30.0
    noise_px: float = 0.0  # std of the tracker-like error added to x and size
    seed: int = 0
    max_obstacles: int = MAX_OBSTACLES
    sensor: ObstacleSensor = field(default_factory=lambda: ObstacleSensor())

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.pose = np.zeros((self.n, 3))
        self.wheels = np.zeros((self.n, 2))
        self.target_start = np.zeros((self.n, 2))
        self.t = np.zeros(self.n)
        m = self.max_obstacles
        self.obs_start = np.zeros((self.n, m, 2))
        self.obs_r = np.full((self.n, m), 0.05)
        self.obs_h = np.full((self.n, m), 0.2)
        self.obs_motion = np.zeros((self.n, m), int)
        self.obs_speed = np.zeros((self.n, m))
        self.obs_path = np.full((self.n, m), 0.1)
        self.obs_active = np.zeros((self.n, m), bool)
        self.colliding = np.zeros((self.n, m), bool)
        self.collisions = np.zeros(self.n, int)

    def reset(self, idx: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
        """Restart robots ``idx`` at the origin facing +x, the ball at (distance, bearing), no
        obstacles."""
        self.pose[idx] = 0.0
        self.wheels[idx] = 0.0
        self.t[idx] = 0.0
        self.target_start[idx, 0] = distance * np.cos(bearing)
        self.target_start[idx, 1] = distance * np.sin(bearing)
        self.obs_active[idx] = False
        self.colliding[idx] = False
        self.collisions[idx] = 0

    def place(self, i: int, ball: tuple[float, float] | None,
              obstacles: tuple[Obstacle, ...]) -> None:
        """Restart robot ``i`` at the origin facing +x with this ball (None: far away, never
        seen) and these obstacles (a drawn ``layouts.Layout``)."""
        far = (1e3, 1e3) if ball is None else ball
        self.reset(np.array([i]), np.array([np.hypot(*far)]),
                   np.array([np.arctan2(far[1], far[0])]))
        if len(obstacles) > self.max_obstacles:
            raise ValueError(f"{len(obstacles)} obstacles, but this geometric world has "
                             f"{self.max_obstacles} slots (max_obstacles)")
        for k, o in enumerate(obstacles):
            self.obs_start[i, k] = (o.x, o.y)
            self.obs_r[i, k], self.obs_h[i, k] = o.radius, o.height
            self.obs_motion[i, k] = physics.MOTIONS.index(o.motion)
            self.obs_speed[i, k], self.obs_path[i, k] = o.speed, o.path_radius
            self.obs_active[i, k] = True

    def pose_of(self, i: int) -> np.ndarray:
        """Robot ``i``'s pose (x, y, theta)."""
        return self.pose[i]

    def target_xy(self) -> np.ndarray:
        """Ball centres now (E, 2)."""
        return physics.path_positions(self.target_start, self.target.motion_code,
                                      self.target.speed, self.target.path_radius, self.t)

    def obstacle_xy(self) -> np.ndarray:
        """Obstacle centres now (E, M, 2)."""
        return physics.path_positions(self.obs_start, self.obs_motion, self.obs_speed,
                                      self.obs_path, self.t[:, None])

    def obstacle_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Image boxes (E, M, 4) of the obstacles and whether each is in view (E, M)."""
        return physics.obstacle_boxes(self.camera, self.pose, self.obstacle_xy(), self.obs_r,
                                      self.obs_h, self.obs_active)

    def observe(self) -> Observation:
        """The ball's image: found when wholly in the image and not behind a nearer obstacle;
        x and apparent diameter."""
        xy = self.target_xy()
        u, v, d, found = physics.ball_image(self.camera, self.pose, xy, self.target.radius)
        if self.obs_active.any():
            boxes, seen = self.obstacle_boxes()
            ball_range = np.hypot(xy[:, 0] - self.pose[:, 0], xy[:, 1] - self.pose[:, 1])
            oxy = self.obstacle_xy()
            obs_range = np.hypot(oxy[..., 0] - self.pose[:, 0:1], oxy[..., 1] - self.pose[:, 1:2])
            nearer = seen & (obs_range < ball_range[:, None])
            over = ((u[:, None] > boxes[..., 0] - d[:, None] / 4)
                    & (u[:, None] < boxes[..., 0] + boxes[..., 2] + d[:, None] / 4)
                    & (v[:, None] > boxes[..., 1]))
            found &= ~(nearer & over).any(axis=1)
        x, size = u, d
        if self.noise_px > 0:
            x = x + self.rng.normal(0, self.noise_px, self.n)
            size = size + self.rng.normal(0, self.noise_px, self.n)
        return Observation(found=found, x=np.where(found, x, 0.0),
                           size=np.where(found, size, 0.0), y=np.where(found, v, 0.0))

    def observe_obstacle(self) -> Observation:
        """The nearest obstacle in view, as the obstacle routine reports its candidate (through
        ``sensor``): found, box centre x, box width (px)."""
        boxes, seen = self.obstacle_boxes()
        width = np.where(seen, boxes[..., 2], -1.0)
        k = width.argmax(axis=1)
        rows = np.arange(self.n)
        found = seen[rows, k] & (self.rng.random(self.n) >= self.sensor.miss)
        b = boxes[rows, k]
        x, size = b[:, 0] + b[:, 2] / 2, np.minimum(self.sensor.gain * b[:, 2], self.sensor.cap)
        if self.noise_px > 0:
            x = x + self.rng.normal(0, self.noise_px, self.n)
            size = size + self.rng.normal(0, self.noise_px, self.n)
        return Observation(found=found, x=np.where(found, x, 0.0),
                           size=np.where(found, size, 0.0))

    def touching(self) -> np.ndarray:
        """Contact with the ball per robot (within reach, in front)."""
        return physics.touching(self.pose, self.target_xy(), self.target.radius)

    def hold(self, actions: np.ndarray, frames: int, active: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray] | None:
        """``frames`` steps with ``actions`` held (robots not ``active``, or touching the ball,
        stopped), in one compiled call (``physics.drive``) when no obstacle stands in any
        world; (touched, frames taken) per robot, or None when there are obstacles (step them
        frame by frame)."""
        if self.obs_active.any():
            return None
        times = np.empty((self.n, frames))
        now = self.t
        for f in range(frames):  # summed frame by frame, as ``step`` does
            now = now + self.dt
            times[:, f] = now
        balls = np.ascontiguousarray(physics.path_positions(
            self.target_start[:, None], self.target.motion_code, self.target.speed,
            self.target.path_radius, times))
        p = self.params
        touched, taken = physics.drive(
            self.pose, self.wheels, np.ascontiguousarray(self.wheel_table[actions], float),
            np.ascontiguousarray(active, bool), balls, float(self.target.radius),
            physics.lag_gain(p, self.dt), p.radius_r, p.radius_l, p.wheel_base, self.dt,
            np.ascontiguousarray(self.wheel_table[STOP_ACTION], float))
        self.t = now
        return touched, taken

    def step(self, actions: np.ndarray) -> np.ndarray:
        """One dt for every robot: motor lag, eq. (1), midpoint integration, the ball and the
        obstacles move, footprints stopped at obstacles; which robots began a collision."""
        self.wheels = motor_lag(self.params, self.wheels, self.wheel_table[actions], self.dt)
        v, w = pws_velocity(self.params, self.wheels[:, 0], self.wheels[:, 1])
        self.pose = physics.integrate(self.pose, v, w, self.dt)
        self.t += self.dt
        if not self.obs_active.any():
            return np.zeros(self.n, bool)
        self.pose, touch = physics.collide(self.pose, self.obstacle_xy(), self.obs_r,
                                           self.obs_active)
        onset = (touch & ~self.colliding).any(axis=1)
        self.collisions += (touch & ~self.colliding).sum(axis=1)
        self.colliding = touch
        return onset
