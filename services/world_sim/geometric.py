"""The paper's computer simulation (§4.2.3): a vectorised geometric world, no pixels.

E robots at once, the same kinematics (eq. (1), motor lag) and camera projection as the pixel
world; each step gives what the target tracker would report: found, image x, apparent size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.core import TrueParams, motor_lag, pws_velocity
from roboinfant.world_sim.target import CONTACT_DISTANCE, TargetSpec


def project_many(cam: Camera, poses: np.ndarray, points: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Pixel (E, 2) and depth (E,) of one world point per pose (the camera of ``Camera``)."""
    th = poses[:, 2]
    c, s = np.cos(th), np.sin(th)
    st, ct = math.sin(cam.tilt), math.cos(cam.tilt)
    rel = points - np.c_[poses[:, 0] + cam.forward * c, poses[:, 1] + cam.forward * s,
                         np.full(len(poses), cam.height_m)]
    fwd = rel[:, 0] * c + rel[:, 1] * s  # along the heading
    right = rel[:, 0] * s - rel[:, 1] * c
    up = rel[:, 2]
    xc = right
    yc = -(st * fwd + ct * up)
    zc = ct * fwd - st * up
    with np.errstate(divide="ignore", invalid="ignore"):
        u = xc / zc * cam.focal + (cam.width - 1) / 2
        v = yc / zc * cam.focal + (cam.height - 1) / 2
    return np.c_[u, v], zc


@dataclass
class Observation:
    """What the target routine sees per robot: found, x (px), size (px)."""

    found: np.ndarray
    x: np.ndarray
    size: np.ndarray


@dataclass
class GeometricWorld:
    """E pursuit worlds stepping together; seeded."""

    n: int
    wheel_table: np.ndarray  # (25, 2) omega_r, omega_l per action (the motor's map)
    target: TargetSpec = field(default_factory=TargetSpec)
    params: TrueParams = field(default_factory=TrueParams)
    camera: Camera = field(default_factory=Camera)
    dt: float = 1.0 / 30.0
    noise_px: float = 0.0  # std of the tracker-like error added to x and size
    seed: int = 0

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.pose = np.zeros((self.n, 3))
        self.wheels = np.zeros((self.n, 2))
        self.target_start = np.zeros((self.n, 2))
        self.t = np.zeros(self.n)

    def reset(self, idx: np.ndarray, distance: np.ndarray, bearing: np.ndarray) -> None:
        """Restart robots ``idx`` at the origin facing +x, the ball at (distance, bearing)."""
        self.pose[idx] = 0.0
        self.wheels[idx] = 0.0
        self.t[idx] = 0.0
        self.target_start[idx] = np.c_[distance * np.cos(bearing), distance * np.sin(bearing)]

    def target_xy(self) -> np.ndarray:
        """Ball centres now (E, 2)."""
        if self.target.motion == "still" or self.target.speed == 0:
            return self.target_start
        r = self.target.path_radius
        w = self.target.speed / r
        return np.c_[self.target_start[:, 0] - r + r * np.cos(w * self.t),
                     self.target_start[:, 1] + r * np.sin(w * self.t)]

    def observe(self) -> Observation:
        """The ball's image: found when wholly in the image, x and apparent diameter."""
        xy = self.target_xy()
        pts = np.c_[xy, np.full(self.n, self.target.radius)]
        uv, z = project_many(self.camera, self.pose, pts)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.where(z > self.target.radius, 2 * self.camera.focal * self.target.radius / z,
                         0.0)
        r = d / 2
        found = ((z > self.target.radius) & (uv[:, 0] >= r)
                 & (uv[:, 0] <= self.camera.width - 1 - r)
                 & (uv[:, 1] >= r) & (uv[:, 1] <= self.camera.height - 1 - r))
        x, size = uv[:, 0], d
        if self.noise_px > 0:
            x = x + self.rng.normal(0, self.noise_px, self.n)
            size = size + self.rng.normal(0, self.noise_px, self.n)
        return Observation(found=found, x=np.where(found, x, 0.0),
                           size=np.where(found, size, 0.0))

    def touching(self) -> np.ndarray:
        """Contact per robot (the ball within reach, in front)."""
        xy = self.target_xy()
        dx, dy = xy[:, 0] - self.pose[:, 0], xy[:, 1] - self.pose[:, 1]
        ahead = dx * np.cos(self.pose[:, 2]) + dy * np.sin(self.pose[:, 2])
        return (np.hypot(dx, dy) <= CONTACT_DISTANCE) & (ahead > 0)

    def step(self, actions: np.ndarray) -> None:
        """One dt for every robot: motor lag, eq. (1), midpoint integration, ball motion."""
        self.wheels = motor_lag(self.params, self.wheels, self.wheel_table[actions], self.dt)
        v, w = pws_velocity(self.params, self.wheels[:, 0], self.wheels[:, 1])
        mid = self.pose[:, 2] + w * self.dt / 2
        self.pose[:, 0] += v * self.dt * np.cos(mid)
        self.pose[:, 1] += v * self.dt * np.sin(mid)
        th = self.pose[:, 2] + w * self.dt
        self.pose[:, 2] = np.arctan2(np.sin(th), np.cos(th))
        self.t += self.dt
