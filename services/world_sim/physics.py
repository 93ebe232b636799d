"""The world's physics, written once and vectorised over E robots: eq. (1), motor lag,
integration, ball and obstacle motion, camera projection, contact and collision.

The pixel world calls every function here with E = 1; the geometric world (the paper's computer
simulation) with E robots at once. Eq. (1), the motor lag, the pose step, contact, the
projection and the ball's disc are compiled (numba): the per-robot loops here call the scalar
ones, and so does ``drive``, the geometric learner's frames on an open floor in one call.
``warm_up`` loads them before a service's first step. Pure numpy and numba, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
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


@nb.njit(cache=True)
def eq1(rr, rl, base, omega_r, omega_l):
    """Eq. (1) itself: (v, omega) from the wheel radii, the wheel base and the wheels' angular
    velocities (floats or arrays; compiled, so the learner's kernel calls it too)."""
    return rr / 2 * omega_r + rl / 2 * omega_l, rr / base * omega_r - rl / base * omega_l


def pws_velocity(params: TrueParams, omega_r, omega_l):
    """Eq. (1): translation v and rotation omega from the wheels' angular velocities (floats,
    or numpy arrays for many robots at once)."""
    return eq1(params.radius_r, params.radius_l, params.wheel_base, omega_r, omega_l)


def lag_gain(params: TrueParams, dt: float) -> float:
    """The share of the gap to the commanded wheel speed closed in dt (first-order lag)."""
    return 1.0 - math.exp(-dt / params.motor_lag)


@nb.njit(cache=True)
def lag(wheels, command, gain: float):
    """First-order lag: the wheels' speeds ``gain`` of the way to the commanded ones (floats or
    arrays; compiled, so the learner's kernel calls it too)."""
    return wheels + gain * (command - wheels)


def motor_lag(params: TrueParams, wheels: np.ndarray, command: np.ndarray, dt: float
              ) -> np.ndarray:
    """The wheels' speeds after dt of first-order lag towards the commanded ones."""
    return lag(np.asarray(wheels, float), np.asarray(command, float), lag_gain(params, dt))


@nb.njit(cache=True)
def _pose_step(x: float, y: float, th: float, v: float, w: float, dt: float
               ) -> tuple[float, float, float]:
    mid = th + w * dt / 2
    t2 = th + w * dt
    return x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), math.atan2(math.sin(t2),
                                                                              math.cos(t2))


@nb.njit(cache=True)
def _integrate(poses: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    out = np.empty((poses.shape[0], 3))
    for i in range(poses.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _pose_step(poses[i, 0], poses[i, 1], poses[i, 2],
                                                     v[i], w[i], dt)
    return out


def integrate(poses: np.ndarray, v: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """Advance poses (E, 3) = (x, y, theta) by v, omega (E,) for dt (midpoint rule)."""
    poses = np.ascontiguousarray(poses, float)
    n = len(poses)
    return _integrate(poses, np.broadcast_to(np.asarray(v, float), (n,)),
                      np.broadcast_to(np.asarray(w, float), (n,)), float(dt))


@nb.njit(cache=True)
def _touch(px: float, py: float, th: float, bx: float, by: float, radius: float) -> bool:
    dx, dy = bx - px, by - py
    return (math.hypot(dx, dy) <= ROBOT_RADIUS + radius) and (
        dx * math.cos(th) + dy * math.sin(th) > 0)


@nb.njit(cache=True)
def _touching(poses: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    out = np.empty(poses.shape[0], np.bool_)
    for i in range(poses.shape[0]):
        out[i] = _touch(poses[i, 0], poses[i, 1], poses[i, 2], centres[i, 0], centres[i, 1],
                        radius)
    return out


@nb.njit(cache=True, nogil=True)
def drive(poses: np.ndarray, wheels: np.ndarray, commands: np.ndarray, active: np.ndarray,
          balls: np.ndarray, radius: float, gain: float, rr: float, rl: float, base: float,
          dt: float, stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """F frames of E robots on an open floor, in place: motor lag, eq. (1), integration, and
    contact with the ball at ``balls`` (E, F, 2) after each frame. A robot holds its command
    (E, 2) while ``active`` and until it touches the ball, then gets ``stop``; (touched, frames
    taken) per robot, as stepping frame by frame gives."""
    n, frames = poses.shape[0], balls.shape[1]
    touched = np.zeros(n, np.bool_)
    taken = np.zeros(n, np.int64)
    for i in range(n):
        x, y, th = poses[i, 0], poses[i, 1], poses[i, 2]
        wr, wl = wheels[i, 0], wheels[i, 1]
        for f in range(frames):
            going = active[i] and not touched[i]
            cr, cl = (commands[i, 0], commands[i, 1]) if going else (stop[0], stop[1])
            wr, wl = lag(wr, cr, gain), lag(wl, cl, gain)
            v, w = eq1(rr, rl, base, wr, wl)
            x, y, th = _pose_step(x, y, th, v, w, dt)
            if going:
                taken[i] += 1
                touched[i] = _touch(x, y, th, balls[i, f, 0], balls[i, f, 1], radius)
        poses[i, 0], poses[i, 1], poses[i, 2] = x, y, th
        wheels[i, 0], wheels[i, 1] = wr, wl
    return touched, taken


def path_positions(start: np.ndarray, motion: np.ndarray, speed: np.ndarray,
                   path_radius: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where balls or obstacles (..., 2) are at time t: ``still``; ``circle``, a circle through
    the start centred path_radius to its -x side; ``shuttle``, back and forth along y by
    ±path_radius. ``motion`` holds indices into MOTIONS; every argument broadcasts."""
    start = np.asarray(start, float)
    if np.ndim(motion) == 0 and motion == 0 and np.shape(t) == start.shape[:-1]:
        return start.copy()  # one still thing per time: where it started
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


@nb.njit(cache=True)
def _point_image(px: float, py: float, c: float, s: float, x: float, y: float, z: float,
                 focal: float, cx: float, cy: float, height: float, forward: float, st: float,
                 ct: float) -> tuple[float, float, float]:
    """(u, v, depth) of world point (x, y, z) from the robot at (px, py) heading (c, s) =
    (cos, sin) of theta, the camera tilted by (st, ct) = (sin, cos) of its tilt."""
    ox, oy = px + forward * c, py + forward * s
    rx, ry, up = x - ox, y - oy, z - height
    fwd = rx * c + ry * s  # along the heading
    xc = rx * s - ry * c  # to the right
    yc = -(st * fwd + ct * up)
    zc = ct * fwd - st * up
    if zc != 0.0:
        return xc / zc * focal + cx, yc / zc * focal + cy, zc
    # on the camera's plane: as numpy's division gives
    return (math.copysign(math.inf, xc) if xc != 0.0 else math.nan,
            math.copysign(math.inf, yc) if yc != 0.0 else math.nan, zc)


@nb.njit(cache=True)
def _project(poses: np.ndarray, points: np.ndarray, focal: float, cx: float, cy: float,
             height: float, forward: float, tilt: float) -> tuple[np.ndarray, np.ndarray]:
    e, m = points.shape[0], points.shape[1]
    uv, depth = np.empty((e, m, 2)), np.empty((e, m))
    st, ct = math.sin(tilt), math.cos(tilt)
    for i in range(e):
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        for j in range(m):
            uv[i, j, 0], uv[i, j, 1], depth[i, j] = _point_image(
                poses[i, 0], poses[i, 1], c, s, points[i, j, 0], points[i, j, 1],
                points[i, j, 2], focal, cx, cy, height, forward, st, ct)
    return uv, depth


def project(cam: Camera, poses: np.ndarray, points: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """The camera projection: pixels (E, M, 2) and depths (E, M) of world points (E, M, 3)
    seen from robot poses (E, 3). Points behind the camera get depth <= 0."""
    return _project(np.ascontiguousarray(poses, float), np.ascontiguousarray(points, float),
                    float(cam.focal), (cam.width - 1) / 2, (cam.height - 1) / 2,
                    float(cam.height_m), float(cam.forward), float(cam.tilt))


@nb.njit(cache=True)
def _disc(u: float, v: float, z: float, radius: float, focal: float, width: int, height: int
          ) -> tuple[float, float, float, bool]:
    if not z > radius:  # not in front of the camera
        return 0.0, 0.0, 0.0, False
    d = 2 * focal * radius / z
    r = d / 2
    return u, v, d, r <= u <= width - 1 - r and r <= v <= height - 1 - r


@nb.njit(cache=True)
def _ball_disc(uv: np.ndarray, z: np.ndarray, radius: float, focal: float, width: int,
               height: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    e = z.shape[0]
    u, v, d, visible = np.zeros(e), np.zeros(e), np.zeros(e), np.zeros(e, np.bool_)
    for i in range(e):
        u[i], v[i], d[i], visible[i] = _disc(uv[i, 0, 0], uv[i, 0, 1], z[i, 0], radius, focal,
                                             width, height)
    return u, v, d, visible


def ball_image(cam: Camera, poses: np.ndarray, centres: np.ndarray, radius: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(u, v, diameter px, visible), each (E,), of a ball of ``radius`` resting at centres
    (E, 2): its centre's projection and apparent diameter 2 f r / depth; visible when the whole
    ball is in the image."""
    pts = np.empty((len(centres), 1, 3))
    pts[:, 0, :2], pts[:, 0, 2] = centres, radius
    uv, z = project(cam, poses, pts)
    return _ball_disc(uv, z, float(radius), float(cam.focal), int(cam.width), int(cam.height))


def touching(poses: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """Contact with the ball (E,): within the bumper's reach of the robot centre, in front."""
    return _touching(np.ascontiguousarray(poses, float), np.ascontiguousarray(centres, float),
                     float(radius))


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


def warm_up() -> None:
    """Load the compiled kernels once (eq. (1), poses, contact, projection, the ball's disc),
    so that a service's first step is as quick as the others."""
    poses, one = np.zeros((1, 3)), np.ones(1)
    pws_velocity(TrueParams(), one, one)
    pws_velocity(TrueParams(), 1.0, 1.0)
    motor_lag(TrueParams(), np.zeros(2), np.ones(2), 0.1)
    motor_lag(TrueParams(), np.zeros((1, 2)), np.ones((1, 2)), 0.1)
    integrate(poses, one, one, 0.1)
    touching(poses, np.ones((1, 2)), 0.05)
    ball_image(Camera(), poses, np.ones((1, 2)), 0.05)
