"""The simulated world: PWS kinematics (eq. (1)) with hidden true parameters, and the camera.

Pure code: numpy and OpenCV in, numpy out; no bus. The robot's true wheel radii, wheel base and
motor lag live in ``TrueParams``; no other service is told them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from roboinfant.world_sim import target as tgt
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.envs import Environment

__all__ = ["Camera", "TrueParams", "World", "pws_velocity", "integrate_pose"]


@dataclass(frozen=True)
class TrueParams:
    """The robot's true apparatus, known only to the simulator."""

    radius_r: float = 0.0305  # right wheel radius, m
    radius_l: float = 0.0290  # left wheel radius, m (unequal on purpose)
    wheel_base: float = 0.40  # distance between the wheels, m
    motor_lag: float = 0.06  # first-order motor time constant, s


def pws_velocity(params: TrueParams, omega_r, omega_l):
    """Eq. (1): translation v and rotation omega from the wheels' angular velocities (floats,
    or numpy arrays for many robots at once)."""
    rr, rl, base = params.radius_r, params.radius_l, params.wheel_base
    v = rr / 2 * omega_r + rl / 2 * omega_l
    w = rr / base * omega_r - rl / base * omega_l
    return v, w


def motor_lag(params: TrueParams, wheels: np.ndarray, command: np.ndarray, dt: float
              ) -> np.ndarray:
    """The wheels' speeds after dt of first-order lag towards the commanded ones."""
    return wheels + (1.0 - math.exp(-dt / params.motor_lag)) * (command - wheels)


def integrate_pose(pose: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    """Advance (x, y, theta) by v, omega for dt (midpoint rule)."""
    x, y, th = pose
    mid = th + w * dt / 2
    return np.array([x + v * dt * math.cos(mid), y + v * dt * math.sin(mid),
                     math.atan2(math.sin(th + w * dt), math.cos(th + w * dt))])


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


@dataclass
class World:
    """The world simulator: kinematics, floor, camera, noise; seeded and deterministic."""

    env: Environment
    seed: int = 0
    params: TrueParams = field(default_factory=TrueParams)
    camera: Camera = field(default_factory=Camera)
    dt: float = 1.0 / 30.0

    def __post_init__(self) -> None:
        self.texture = make_floor_texture(self.env.floor_seed)
        self.reset()

    def reset(self, pose: tuple[float, float, float] | None = None,
              target: tuple[float, float] | None = None) -> None:
        """Start again at ``pose`` (default: the environment's start), wheels at rest, the ball
        (if the environment has one) at ``target`` (default: the environment's)."""
        self.rng = np.random.default_rng(self.seed)
        start = np.array(pose if pose is not None else self.env.start_pose, dtype=float)
        self.state = WorldState(pose=start, wheels=np.zeros(2))
        self.target_spec = self.env.target_spec()
        if self.target_spec is not None:
            ts = np.array(target if target is not None else self.env.target_start, float)
            self.state.target_start, self.state.target = ts, ts.copy()
            self._ball = tgt.ball_texture()
        self._noise_bank = None
        if self.env.sensor_noise > 0:
            shape = (8, self.camera.height, self.camera.width)
            self._noise_bank = np.round(self.rng.normal(0.0, self.env.sensor_noise, shape)
                                        ).astype(np.int16)

    def step(self, omega_r: float, omega_l: float) -> None:
        """Advance dt: first-order motor lag towards the command, then eq. (1)."""
        st = self.state
        st.wheels = motor_lag(self.params, st.wheels, np.array([omega_r, omega_l]), self.dt)
        v, w = pws_velocity(self.params, float(st.wheels[0]), float(st.wheels[1]))
        st.pose = integrate_pose(st.pose, v, w, self.dt)
        st.t += self.dt
        st.step += 1
        if self.target_spec is not None and st.target_start is not None:
            st.target = tgt.target_position(self.target_spec, st.target_start, st.t)
            st.touched = tgt.touching(st.pose, st.target)

    def target_image(self) -> tuple[float, float, float, bool] | None:
        """(u, v, diameter, visible) of the ball in the image now, or None without a ball."""
        if self.target_spec is None or self.state.target is None:
            return None
        return tgt.image_of(self.camera, self.state.pose, self.state.target,
                            self.target_spec.radius)

    def velocity(self) -> tuple[float, float]:
        """True (v, omega) now, eq. (1) of the lagged wheels."""
        return pws_velocity(self.params, float(self.state.wheels[0]),
                            float(self.state.wheels[1]))

    def render(self) -> np.ndarray:
        """The camera image (uint8, height x width) of the floor at the current pose."""
        period = self.texture.shape[0] * FLOOR_RES
        x, y, th = self.state.pose
        pose = np.array([x % period, y % period, th])  # the floor repeats: stay near the origin
        to_tex = np.diag([1 / FLOOR_RES, 1 / FLOOR_RES, 1.0])
        m = to_tex @ np.linalg.inv(self.camera.floor_homography(pose))
        img = cv2.warpPerspective(self.texture, m, (self.camera.width, self.camera.height),
                                  flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                  borderMode=cv2.BORDER_WRAP)
        ball = self.target_image()
        if ball is not None and ball[2] > 0:
            u, v, d, _ = ball
            if -d < u < self.camera.width + d and -d < v < self.camera.height + d:
                tgt.draw_ball(img, self._ball, u, v, d)
        gain = 1.0 + self.env.lighting_drift * math.sin(2 * math.pi * self.state.t / 20.0)
        if self._noise_bank is None and gain == 1.0:
            return img
        out = img.astype(np.int16)
        if gain != 1.0:
            out = (out * gain).astype(np.int16)
        if self._noise_bank is not None:
            out += self._noise_bank[int(self.rng.integers(len(self._noise_bank)))]
        return np.clip(out, 0, 255).astype(np.uint8)
