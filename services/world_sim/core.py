"""The simulated world: one robot under ``physics`` (eq. (1), motion, contact, collision), the
floor, the ball and the obstacles rendered through the camera.

Pure code: numpy and OpenCV in, numpy out; no bus. The robot's true wheel radii, wheel base and
motor lag live in ``TrueParams``; no other service is told them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.world_sim import ball as tgt
from roboinfant.world_sim import exposure, layouts, physics
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.cylinders import draw_cylinder, obstacle_texture
from roboinfant.world_sim.envs import Environment, Obstacle
from roboinfant.world_sim.physics import TrueParams, motor_lag, pws_velocity

__all__ = ["Camera", "TrueParams", "World", "pws_velocity", "motor_lag", "integrate_pose"]

LABEL_FLOOR, LABEL_BALL = -1, -2  # render labels; obstacles are labelled 0, 1, ...


def integrate_pose(pose: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """Advance one pose (x, y, theta) by v, omega for dt (physics.integrate with one robot)."""
    return physics.integrate(np.asarray(pose, float)[None], np.array([v]), np.array([w]), dt)[0]


@functools.lru_cache(maxsize=8)
def make_floor_texture(seed: int, size: int = 1024) -> np.ndarray:
    """A periodic band-passed noise texture (uint8), seamless under BORDER_WRAP (cached and
    read-only: worlds of one floor share it)."""
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((size, size))
    fy = np.fft.fftfreq(size)[:, None]
    fx = np.fft.fftfreq(size)[None, :]
    r = np.hypot(fx, fy)
    # texture pixels are FLOOR_RES metres: keep wavelengths between ~1.6 cm and ~20 cm
    band = (r > 1 / 50) & (r < 1 / 4)
    amp = np.where(band, 1.0 / np.maximum(r, 1e-6) ** 0.5, 0.0)
    tex = np.real(np.fft.ifft2(np.fft.fft2(noise) * amp))
    tex = (tex - tex.mean()) / (tex.std() + 1e-9)
    out = np.clip(128 + 40 * tex, 0, 255).astype(np.uint8)
    out.flags.writeable = False
    return out


FLOOR_RES = 0.004  # metres per texture pixel


@functools.lru_cache(maxsize=8)
def blurred_floor_texture(seed: int, size: int = 1024) -> np.ndarray:
    """The floor texture low-passed for the far rows, where one image pixel spans several
    texture pixels (a camera's optics would blur what the warp alone would alias)."""
    out = cv2.GaussianBlur(make_floor_texture(seed, size), (0, 0), 1.5,
                           borderType=cv2.BORDER_WRAP)
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=8)
def far_weights(camera: Camera) -> np.ndarray:
    """Per image row (height, 1), how much of the blurred floor to use: 0 where one pixel
    spans at most one texture pixel along the floor, rising to 1 at three."""
    h_inv = np.linalg.inv(camera.floor_homography(np.zeros(3)))
    rows = np.arange(camera.height, dtype=float)
    pts = np.stack([np.full_like(rows, (camera.width - 1) / 2), rows, np.ones_like(rows)], 1)
    floor = pts @ h_inv.T
    floor = floor[:, :2] / floor[:, 2:]
    step = np.abs(np.gradient(floor[:, 0])) / FLOOR_RES  # texture pixels per image row
    return np.clip((step - 1.0) / 2.0, 0.0, 1.0).astype(np.float32)[:, None]


@functools.lru_cache(maxsize=8)
def view_margin(camera: Camera, size: int = 1024) -> int | None:
    """Texture pixels from the robot to the farthest floor point the image samples, plus the
    bilinear margin; None when the image reaches the horizon or farther than ``size``."""
    rot, centre = camera.extrinsics(np.zeros(3))
    w, h = camera.width, camera.height
    corners = np.array([[-1.0, -1.0, 1.0], [w, -1.0, 1.0], [-1.0, h, 1.0], [w, h, 1.0]])
    rays = corners @ np.linalg.inv(camera.intrinsics()).T @ rot  # rows: world directions
    if np.any(rays[:, 2] >= 0):
        return None
    floor = centre[:2] + rays[:, :2] * (-centre[2] / rays[:, 2])[:, None]
    margin = int(math.ceil(float(np.hypot(*floor.T).max()) / FLOOR_RES)) + 3
    return margin if margin <= size else None


@functools.lru_cache(maxsize=2)  # a world's two starts; each parents' episode has a new seed
def noise_bank(seed: int, sigma: float, shape: tuple[int, int, int]
               ) -> tuple[np.ndarray, dict]:
    """The sensor noise frames of an episode of ``seed`` (read-only: the worlds of one seed
    share them) and the state its generator, ``default_rng(seed)``, is in after drawing them.
    Drawing 600,000 normals takes about 10 ms; every World starts an episode twice (built, then
    placed), and a reset builds a World."""
    rng = np.random.default_rng(seed)
    bank = np.round(rng.normal(0.0, sigma, shape)).astype(np.int16)
    bank.flags.writeable = False
    return bank, rng.bit_generator.state


@functools.lru_cache(maxsize=8)
def padded_floor(seed: int, margin: int, blurred: bool) -> np.ndarray:
    """The floor texture (or its blurred copy) with ``margin`` pixels of its own wrap around it,
    so the warp reads inside it with a constant border, about 5x faster than BORDER_WRAP."""
    tex = blurred_floor_texture(seed) if blurred else make_floor_texture(seed)
    out = np.pad(tex, margin, mode="wrap")
    out.flags.writeable = False
    return out


@dataclass
class WorldState:
    """Everything that changes as the world steps."""

    pose: np.ndarray
    wheels: np.ndarray  # actual omega_r, omega_l after motor lag
    t: float = 0.0
    step: int = 0
    target_start: np.ndarray | None = None  # ball start (x, y); None: no target
    target: np.ndarray | None = None  # ball now (x, y)
    touched: bool = False
    obstacles: np.ndarray | None = None  # (M, 2) obstacle centres now
    colliding: np.ndarray | None = None  # (M,) obstacles the footprint touches now
    collisions: int = 0  # collision onsets so far


@dataclass
class World:
    """The world simulator: kinematics, floor, camera, noise; seeded and deterministic."""

    env: Environment
    seed: int = 0
    params: TrueParams | None = None  # None: the environment's body's
    camera: Camera | None = None  # None: the environment's body's
    dt: float = 1.0 / 30.0

    def __post_init__(self) -> None:
        if self.params is None:
            self.params = self.env.body.params()
        if self.camera is None:
            self.camera = self.env.body.camera()
        self.texture = make_floor_texture(self.env.floor_seed)
        self._blurred = blurred_floor_texture(self.env.floor_seed)
        self._margin = view_margin(self.camera, self.texture.shape[0])
        self._border = cv2.BORDER_WRAP
        if self._margin is not None:  # the view fits in the padded floor: no wrap to compute
            self.texture = padded_floor(self.env.floor_seed, self._margin, False)
            self._blurred = padded_floor(self.env.floor_seed, self._margin, True)
            self._border = cv2.BORDER_CONSTANT
        self.reset()

    def reset(self, pose: tuple[float, float, float] | None = None,
              target: tuple[float, float] | None = None,
              obstacles: tuple[Obstacle, ...] | None = None) -> None:
        """Start again, wheels at rest: the robot at ``pose``, the ball (if the environment has
        one) at ``target``, the obstacles ``obstacles``; each defaults to the episode's layout
        (the environment's own, or drawn from ``seed`` for the youth and clutter layouts)."""
        self.rng = np.random.default_rng(self.seed)
        self.t0 = 0.0  # sim time at the episode's start (the ball and obstacles start moving)
        self.layout = layouts.draw(self.env, self.seed)
        start = np.array(pose if pose is not None else self.layout.start, dtype=float)
        self.state = WorldState(pose=start, wheels=np.zeros(2))
        self.target_spec = self.env.target_spec()
        if self.target_spec is not None:
            where = target if target is not None else (self.layout.ball or self.env.target_start)
            ts = np.array(where, float)
            self.state.target_start, self.state.target = ts, ts.copy()
            self._ball = tgt.ball_texture()
            self._ball_patches: dict = {}  # the ball at the sizes drawn lately
        self.set_obstacles(self.layout.obstacles if obstacles is None else obstacles)
        self._noise_bank = None
        if self.env.sensor_noise > 0:  # drawn first from the episode's generator, as ever
            self._noise_bank, after = noise_bank(
                self.seed, self.env.sensor_noise, (8, self.camera.height, self.camera.width))
            self.rng.bit_generator.state = after

    def set_obstacles(self, obstacles: tuple[Obstacle, ...]) -> None:
        """Place these obstacles (their start positions, at the current time)."""
        self.obstacle_list = tuple(obstacles)
        m = len(self.obstacle_list)
        self._obs_start = np.array([[o.x, o.y] for o in obstacles], float).reshape(m, 2)
        self._obs_r = np.array([o.radius for o in obstacles], float)
        self._obs_h = np.array([o.height for o in obstacles], float)
        self._obs_motion = np.array([physics.MOTIONS.index(o.motion) for o in obstacles], int)
        self._obs_speed = np.array([o.speed for o in obstacles], float)
        self._obs_path = np.array([o.path_radius for o in obstacles], float)
        self._obs_tex = [obstacle_texture(self.seed * 31 + i) for i in range(m)]
        self.state.obstacles = self._obstacles_at(self.state.t - self.t0)
        self.state.colliding = np.zeros(m, bool)

    def obstacle_table(self) -> np.ndarray:
        """(M, 4) obstacles now: x, y, radius, height (for sim/truth)."""
        return np.concatenate([self.state.obstacles.reshape(-1, 2), self._obs_r[:, None],
                               self._obs_h[:, None]], axis=1)

    def _obstacles_at(self, t: float) -> np.ndarray:
        return physics.path_positions(self._obs_start, self._obs_motion, self._obs_speed,
                                      self._obs_path, np.full(len(self._obs_r), t))

    def step(self, omega_r: float, omega_l: float) -> None:
        """Advance dt: first-order motor lag towards the command, eq. (1), the ball and the
        obstacles move; a footprint that runs into an obstacle is stopped at its surface."""
        st = self.state
        st.wheels = motor_lag(self.params, st.wheels, np.array([omega_r, omega_l]), self.dt)
        v, w = pws_velocity(self.params, st.wheels[:1], st.wheels[1:])
        st.pose = physics.integrate(st.pose[None], v, w, self.dt)[0]
        st.t += self.dt
        st.step += 1
        if len(self._obs_r):
            st.obstacles = self._obstacles_at(st.t - self.t0)
            poses, touch = physics.collide(st.pose[None], st.obstacles[None], self._obs_r[None],
                                           np.ones((1, len(self._obs_r)), bool))
            st.pose = poses[0]
            st.collisions += int((touch[0] & ~st.colliding).sum())
            st.colliding = touch[0]
        if self.target_spec is not None and st.target_start is not None:
            spec = self.target_spec
            st.target = physics.path_positions(st.target_start, spec.motion_code, spec.speed,
                                               spec.path_radius, st.t - self.t0)
            st.touched = bool(physics.touching(st.pose[None], st.target[None], spec.radius)[0])

    def target_image(self) -> tuple[float, float, float, bool] | None:
        """(u, v, diameter, visible) of the ball in the image now, or None without a ball."""
        if self.target_spec is None or self.state.target is None:
            return None
        u, v, d, vis = physics.ball_image(self.camera, self.state.pose[None],
                                          self.state.target[None], self.target_spec.radius)
        return float(u[0]), float(v[0]), float(d[0]), bool(vis[0])

    def obstacle_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Image boxes (M, 4) x, y, w, h of the obstacles now and whether each is in view."""
        boxes, seen = physics.obstacle_boxes(
            self.camera, self.state.pose[None], self.state.obstacles[None], self._obs_r[None],
            self._obs_h[None], np.ones((1, len(self._obs_r)), bool))
        return boxes[0], seen[0]

    def velocity(self) -> tuple[float, float]:
        """True (v, omega) now, eq. (1) of the lagged wheels."""
        return pws_velocity(self.params, float(self.state.wheels[0]),
                            float(self.state.wheels[1]))

    @property
    def floor_period(self) -> float:
        """Metres after which the endless floor repeats."""
        return (self.texture.shape[0] - 2 * (self._margin or 0)) * FLOOR_RES

    def render(self) -> np.ndarray:
        """The camera image (uint8, height x width) at the current pose: the floor, then the
        ball and the obstacles by depth. ``self.labels`` then says what each pixel shows
        (LABEL_FLOOR, LABEL_BALL or the obstacle's index), for evaluation only."""
        pad, period = self._margin or 0, self.floor_period
        x, y, th = self.state.pose
        pose = np.array([x % period, y % period, th])  # the floor repeats: stay near the origin
        to_tex = np.array([[1 / FLOOR_RES, 0.0, pad], [0.0, 1 / FLOOR_RES, pad], [0.0, 0.0, 1.0]])
        m = to_tex @ np.linalg.inv(self.camera.floor_homography(pose))
        size = (self.camera.width, self.camera.height)
        img = cv2.warpPerspective(self.texture, m, size,
                                  flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                  borderMode=self._border)
        far = far_weights(self.camera)
        top = int(np.count_nonzero(far[:, 0] > 0))  # the far rows are the top ones
        if top:
            blur = cv2.warpPerspective(self._blurred, m, (size[0], top),
                                       flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                       borderMode=self._border)
            exposure.blend_far(img, blur, far)
        self.labels = np.full(img.shape, LABEL_FLOOR, np.int8)
        # a depth per pixel only when an obstacle is drawn against what is nearer
        depth = np.full(img.shape, np.inf) if len(self._obs_r) else None
        ball = self.target_image()
        if ball is not None and ball[2] > 0:
            u, v, d, _ = ball
            if -d < u < self.camera.width + d and -d < v < self.camera.height + d:
                painted = tgt.draw_ball(img, self._ball, u, v, d, self._ball_patches)
                if painted is not None:
                    if depth is not None:
                        _, z = physics.project(self.camera, self.state.pose[None], np.array(
                            [[[*self.state.target, self.target_spec.radius]]]))
                        depth[painted] = float(z[0, 0])
                    self.labels[painted] = LABEL_BALL
        if len(self._obs_r):
            boxes, seen = self.obstacle_boxes()
            for i in np.flatnonzero(seen):
                draw_cylinder(img, depth, self.labels, int(i), self.camera, self.state.pose,
                              self.state.obstacles[i], float(self._obs_r[i]),
                              float(self._obs_h[i]), boxes[i], self._obs_tex[i])
        gain = 1.0 + self.env.lighting_drift * math.sin(2 * math.pi * self.state.t / 20.0)
        if self._noise_bank is None and gain == 1.0:
            return img
        noise = None if self._noise_bank is None else self._noise_bank[
            int(self.rng.integers(len(self._noise_bank)))]
        return exposure.sensor(img, gain, noise)

