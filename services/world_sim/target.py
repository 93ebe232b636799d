"""The target: a patterned ball on the floor, its motion, its image and contact (pure numpy).

The same projection serves the pixel world (drawn into frames) and the geometric world of the
paper's computer simulation (image position and size, no pixels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.world_sim.camera import Camera

CONTACT_DISTANCE = 0.27  # robot centre to target centre at touch, m (bumper + ball radius)


@dataclass(frozen=True)
class TargetSpec:
    """A ball of ``radius`` resting on the floor, still or moving on a circle."""

    radius: float = 0.06
    motion: str = "still"  # still | circle
    speed: float = 0.03  # m/s along the path when moving
    path_radius: float = 0.15  # m, circle radius when moving


def target_position(spec: TargetSpec, start: np.ndarray, t: float) -> np.ndarray:
    """The ball centre (x, y) on the floor at time t for a start point."""
    if spec.motion == "still" or spec.speed == 0:
        return np.asarray(start, float)
    w = spec.speed / spec.path_radius
    # a circle through the start point, centred path_radius to its +x side
    cx, cy = start[0] - spec.path_radius, start[1]
    return np.array([cx + spec.path_radius * math.cos(w * t),
                     cy + spec.path_radius * math.sin(w * t)])


def image_of(cam: Camera, pose: np.ndarray, centre_xy: np.ndarray, radius: float
             ) -> tuple[float, float, float, bool]:
    """(u, v, diameter px, visible) of the ball for a robot pose: the centre's projection and
    the apparent diameter 2 f r / depth; visible when the whole ball is in the image."""
    p = np.array([[centre_xy[0], centre_xy[1], radius]])
    uv, z = cam.project(pose, p)
    depth = float(z[0])
    if depth <= radius:
        return 0.0, 0.0, 0.0, False
    u, v = float(uv[0, 0]), float(uv[0, 1])
    d = 2 * cam.focal * radius / depth
    r = d / 2
    visible = r <= u <= cam.width - 1 - r and r <= v <= cam.height - 1 - r
    return u, v, d, visible


def ball_texture(size: int = 128) -> np.ndarray:
    """The ball's pattern: bright with a dark bar and a dark quadrant (rotation-distinct)."""
    yy, xx = np.mgrid[0:size, 0:size] - (size - 1) / 2
    img = np.full((size, size), 235, np.uint8)
    img[np.abs(yy) < size * 0.12] = 25
    img[(xx > 0) & (yy < 0)] = 60
    return cv2.GaussianBlur(img, (3, 3), 0.8)


def draw_ball(img: np.ndarray, tex: np.ndarray, u: float, v: float, d: float) -> None:
    """Paint the ball (diameter d px at u, v) over the frame in place, clipped to the image."""
    if d < 2:
        return
    size = max(int(round(d)), 2)
    patch = cv2.resize(tex, (size, size), interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[0:size, 0:size] - (size - 1) / 2
    mask = (xx ** 2 + yy ** 2) <= (size / 2) ** 2
    x0, y0 = int(round(u - (size - 1) / 2)), int(round(v - (size - 1) / 2))
    h, w = img.shape
    ix0, iy0, ix1, iy1 = max(x0, 0), max(y0, 0), min(x0 + size, w), min(y0 + size, h)
    if ix0 >= ix1 or iy0 >= iy1:
        return
    sub_m = mask[iy0 - y0:iy1 - y0, ix0 - x0:ix1 - x0]
    sub_p = patch[iy0 - y0:iy1 - y0, ix0 - x0:ix1 - x0]
    region = img[iy0:iy1, ix0:ix1]
    region[sub_m] = sub_p[sub_m]


def touching(pose: np.ndarray, centre_xy: np.ndarray) -> bool:
    """Contact: the ball within CONTACT_DISTANCE of the robot centre, in front of it."""
    dx, dy = centre_xy[0] - pose[0], centre_xy[1] - pose[1]
    ahead = dx * math.cos(pose[2]) + dy * math.sin(pose[2])
    return math.hypot(dx, dy) <= CONTACT_DISTANCE and ahead > 0
