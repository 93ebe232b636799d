"""The world's physics, written once and vectorised over E robots: eq. (1), motor lag,
integration, ball and obstacle motion, camera projection, contact and collision.

The pixel world calls every function here with E = 1; the geometric world (the paper's computer
simulation) with E robots at once. Pure numpy, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roboinfant.world_sim.camera import Camera

ROBOT_RADIUS = 0.21  # the robot's round footprint (bumper), m
MOTIONS = ("still", "circle", "shuttle")  # how a ball or an obstacle moves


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


def integrate(poses: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Advance poses (E, 3) = (x, y, theta) by v, omega (E,) for dt (midpoint rule)."""
    poses = np.asarray(poses, float)
    mid = poses[:, 2] + w * dt / 2
    th = poses[:, 2] + w * dt
    out = np.empty((len(poses), 3))
    out[:, 0] = poses[:, 0] + v * dt * np.cos(mid)
    out[:, 1] = poses[:, 1] + v * dt * np.sin(mid)
    out[:, 2] = np.arctan2(np.sin(th), np.cos(th))
    return out


def path_positions(start: np.ndarray, motion: np.ndarray, speed: np.ndarray,
                   path_radius: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where balls or obstacles (..., 2) are at time t: ``still``; ``circle``, a circle through
    the start centred path_radius to its -x side; ``shuttle``, back and forth along y by
    ±path_radius. ``motion`` holds indices into MOTIONS; every argument broadcasts."""
    start = np.asarray(start, float)
    motion = np.asarray(motion)
    if not motion.any():  # all still (index 0): no path to compute
        return start + np.zeros(np.broadcast_shapes(motion.shape, np.shape(t)) + (1,))
    r = np.maximum(np.asarray(path_radius, float), 1e-9)
    phase = np.asarray(speed, float) / r * np.asarray(t, float)
    circle = np.stack([start[..., 0] - r + r * np.cos(phase),
                       start[..., 1] + r * np.sin(phase)], axis=-1)
    shuttle = np.stack([start[..., 0] + 0.0 * phase, start[..., 1] + r * np.sin(phase)], axis=-1)
    out = np.where((motion == 1)[..., None], circle, start)
    return np.where((motion == 2)[..., None], shuttle, out)


def project(cam: Camera, poses: np.ndarray, points: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """The camera projection: pixels (E, M, 2) and depths (E, M) of world points (E, M, 3)
    seen from robot poses (E, 3). Points behind the camera get depth <= 0."""
    poses = np.asarray(poses, float)
    points = np.asarray(points, float)
    th = poses[:, 2][:, None]
    c, s = np.cos(th), np.sin(th)
    st, ct = math.sin(cam.tilt), math.cos(cam.tilt)
    rx = points[..., 0] - (poses[:, 0][:, None] + cam.forward * c)
    ry = points[..., 1] - (poses[:, 1][:, None] + cam.forward * s)
    up = points[..., 2] - cam.height_m
    fwd = rx * c + ry * s  # along the heading
    xc = rx * s - ry * c  # to the right
    yc = -(st * fwd + ct * up)
    zc = ct * fwd - st * up
    with np.errstate(divide="ignore", invalid="ignore"):
        u = xc / zc * cam.focal + (cam.width - 1) / 2
        v = yc / zc * cam.focal + (cam.height - 1) / 2
    return np.stack([u, v], axis=-1), zc


def ball_image(cam: Camera, poses: np.ndarray, centres: np.ndarray, radius: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(u, v, diameter px, visible), each (E,), of a ball of ``radius`` resting at centres
    (E, 2): its centre's projection and apparent diameter 2 f r / depth; visible when the whole
    ball is in the image."""
    pts = np.empty((len(centres), 1, 3))
    pts[:, 0, :2], pts[:, 0, 2] = centres, radius
    uv, z = project(cam, poses, pts)
    u, v, z = uv[:, 0, 0], uv[:, 0, 1], z[:, 0]
    front = z > radius
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(front, 2 * cam.focal * radius / z, 0.0)
    r = d / 2
    visible = front & (u >= r) & (u <= cam.width - 1 - r) & (v >= r) & (v <= cam.height - 1 - r)
    return np.where(front, u, 0.0), np.where(front, v, 0.0), d, visible


def touching(poses: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """Contact with the ball (E,): within the bumper's reach of the robot centre, in front."""
    dx, dy = centres[:, 0] - poses[:, 0], centres[:, 1] - poses[:, 1]
    ahead = dx * np.cos(poses[:, 2]) + dy * np.sin(poses[:, 2])
    return (np.hypot(dx, dy) <= ROBOT_RADIUS + radius) & (ahead > 0)


def collide(poses: np.ndarray, obs_xy: np.ndarray, obs_r: np.ndarray, active: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Collisions of the robots' footprints with obstacles (E, M): robots pushed back out to
    the obstacle's surface (they cannot drive through), and which obstacles each touches."""
    poses = np.array(poses, float)
    for _ in range(3):  # a few passes settle a robot wedged between two obstacles
        dx = poses[:, 0][:, None] - obs_xy[..., 0]
        dy = poses[:, 1][:, None] - obs_xy[..., 1]
        dist = np.hypot(dx, dy)
        reach = ROBOT_RADIUS + obs_r
        inside = active & (dist < reach)
        if not inside.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            push = np.where(inside, (reach - dist) / np.maximum(dist, 1e-9), 0.0)
        poses[:, 0] += (dx * push).sum(axis=1)
        poses[:, 1] += (dy * push).sum(axis=1)
    dist = np.hypot(poses[:, 0][:, None] - obs_xy[..., 0], poses[:, 1][:, None] - obs_xy[..., 1])
    return poses, active & (dist <= ROBOT_RADIUS + obs_r + 1e-3)


SILHOUETTE_ANGLES = np.linspace(0, 2 * np.pi, 24, endpoint=False)


def obstacle_boxes(cam: Camera, poses: np.ndarray, obs_xy: np.ndarray, obs_r: np.ndarray,
                   obs_h: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Image boxes (E, M, 4) = x, y, w, h (px, clipped to the image) of upright cylinders, from
    their projected rims, and whether each is in view (E, M). Occlusion is not accounted."""
    e, m = obs_r.shape
    ca, sa = np.cos(SILHOUETTE_ANGLES), np.sin(SILHOUETTE_ANGLES)
    k = len(ca)
    rim_x = obs_xy[..., 0][..., None] + obs_r[..., None] * ca  # (E, M, K)
    rim_y = obs_xy[..., 1][..., None] + obs_r[..., None] * sa
    pts = np.stack([np.concatenate([rim_x, rim_x], -1), np.concatenate([rim_y, rim_y], -1),
                    np.concatenate([np.zeros((e, m, k)), np.repeat(obs_h[..., None], k, -1)],
                                   -1)], axis=-1).reshape(e, m * 2 * k, 3)
    uv, z = project(cam, poses, pts)
    uv, z = uv.reshape(e, m, 2 * k, 2), z.reshape(e, m, 2 * k)
    front = z > 0.02
    big = 1e6
    u = np.clip(np.nan_to_num(uv[..., 0]), -big, big)
    v = np.clip(np.nan_to_num(uv[..., 1]), -big, big)
    x0 = np.where(front, u, np.inf).min(-1)
    x1 = np.where(front, u, -np.inf).max(-1)
    y0 = np.where(front, v, np.inf).min(-1)
    y1 = np.where(front, v, -np.inf).max(-1)
    # a rim partly behind the camera leaves the view at the side it goes behind on
    behind = ~front & (z < 0)
    side = np.where(behind, -np.sign(uv[..., 0] - (cam.width - 1) / 2), 0.0)
    partial = front.any(-1) & behind.any(-1)
    x0 = np.where(partial & (side < 0).any(-1), np.minimum(x0, 0.0), x0)
    x1 = np.where(partial & (side > 0).any(-1), np.maximum(x1, cam.width - 1.0), x1)
    y1 = np.where(partial, np.maximum(y1, cam.height - 1.0), y1)
    cx0, cx1 = np.clip(x0, 0, cam.width - 1), np.clip(x1, 0, cam.width - 1)
    cy0, cy1 = np.clip(y0, 0, cam.height - 1), np.clip(y1, 0, cam.height - 1)
    seen = active & front.any(-1) & (cx1 > cx0) & (cy1 > cy0)
    boxes = np.stack([cx0, cy0, cx1 - cx0, cy1 - cy0], -1)
    return np.where(seen[..., None], np.nan_to_num(boxes, posinf=0.0, neginf=0.0), 0.0), seen
