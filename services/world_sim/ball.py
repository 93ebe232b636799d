"""The target: a patterned ball on the floor and how it is drawn (pure numpy and OpenCV).

Its motion, its projection and contact are in ``physics``, shared with the geometric world.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.world_sim.physics import MOTIONS


@dataclass(frozen=True)
class TargetSpec:
    """A ball of ``radius`` resting on the floor, still or moving on a circle."""

    radius: float = 0.06
    motion: str = "still"  # still | circle
    speed: float = 0.03  # m/s along the path when moving
    path_radius: float = 0.15  # m, circle radius when moving

    @property
    def motion_code(self) -> int:
        """The motion's index in physics.MOTIONS."""
        return MOTIONS.index(self.motion)


def ball_texture(size: int = 128) -> np.ndarray:
    """The ball's pattern: bright with a dark bar and a dark quadrant (rotation-distinct)."""
    yy, xx = np.mgrid[0:size, 0:size] - (size - 1) / 2
    img = np.full((size, size), 235, np.uint8)
    img[np.abs(yy) < size * 0.12] = 25
    img[(xx > 0) & (yy < 0)] = 60
    return cv2.GaussianBlur(img, (3, 3), 0.8)


def ball_patch(tex: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The ball's pattern at ``size`` x ``size`` px and its disc (bool mask)."""
    patch = cv2.resize(tex, (size, size), interpolation=cv2.INTER_AREA)
    yy, xx = np.mgrid[0:size, 0:size] - (size - 1) / 2
    return patch, (xx ** 2 + yy ** 2) <= (size / 2) ** 2


PATCHES_KEPT = 8  # sizes a caller's cache keeps (the ball's size changes slowly)


def draw_ball(img: np.ndarray, tex: np.ndarray, u: float, v: float, d: float,
              cache: dict[int, tuple[np.ndarray, np.ndarray]] | None = None
              ) -> np.ndarray | None:
    """Paint the ball (diameter d px at u, v) over the frame in place, clipped to the image;
    the painted pixels' mask (image-sized), or None if nothing was painted. ``cache``: the
    caller's patches of ``tex`` by size, used and filled (the same pixels either way)."""
    if d < 2:
        return None
    size = max(int(round(d)), 2)
    found = None if cache is None else cache.get(size)
    if found is None:
        found = ball_patch(tex, size)
        if cache is not None:
            if len(cache) >= PATCHES_KEPT:
                cache.pop(next(iter(cache)))
            cache[size] = found
    patch, mask = found
    x0, y0 = int(round(u - (size - 1) / 2)), int(round(v - (size - 1) / 2))
    h, w = img.shape
    ix0, iy0, ix1, iy1 = max(x0, 0), max(y0, 0), min(x0 + size, w), min(y0 + size, h)
    if ix0 >= ix1 or iy0 >= iy1:
        return None
    sub_m = mask[iy0 - y0:iy1 - y0, ix0 - x0:ix1 - x0]
    sub_p = patch[iy0 - y0:iy1 - y0, ix0 - x0:ix1 - x0]
    region = img[iy0:iy1, ix0:ix1]
    region[sub_m] = sub_p[sub_m]
    painted = np.zeros(img.shape, bool)
    painted[iy0:iy1, ix0:ix1] = sub_m
    return painted
