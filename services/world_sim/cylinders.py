"""Upright cylinders in the camera image: ray-cast inside each obstacle's box, textured, with
occlusion by depth. Pure numpy and OpenCV.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from roboinfant.world_sim.camera import Camera

TEX_W, TEX_H = 256, 128  # texture pixels around and up a cylinder
TEX_RES = 0.004  # metres per texture pixel up the side


@functools.lru_cache(maxsize=32)
def obstacle_texture(seed: int) -> np.ndarray:
    """An obstacle's own pattern (uint8, TEX_H x TEX_W, periodic around): coarse blotches and
    vertical bands, higher in contrast than the floor, read-only."""
    rng = np.random.default_rng([seed, 0x0B57])
    noise = rng.standard_normal((TEX_H, TEX_W))
    fy = np.fft.fftfreq(TEX_H)[:, None]
    fx = np.fft.fftfreq(TEX_W)[None, :]
    r = np.hypot(fx, fy)
    amp = np.where((r > 1 / 40) & (r < 1 / 5), 1.0, 0.0)
    tex = np.real(np.fft.ifft2(np.fft.fft2(noise) * amp))
    tex = (tex - tex.mean()) / (tex.std() + 1e-9)
    bands = np.sin(2 * np.pi * np.arange(TEX_W) / TEX_W * int(rng.integers(5, 9)))[None, :]
    base = float(rng.uniform(70, 180))
    out = np.clip(base + 45 * tex + 25 * bands, 0, 255).astype(np.uint8)
    out.flags.writeable = False
    return out


def _rays(cam: Camera, pose: np.ndarray, x0: int, y0: int, x1: int, y1: int
          ) -> tuple[np.ndarray, np.ndarray]:
    """World ray directions (h, w, 3) of the pixels in [x0, x1) x [y0, y1), and the centre."""
    rot, centre = cam.extrinsics(pose)
    kinv = np.linalg.inv(cam.intrinsics())
    uu, vv = np.meshgrid(np.arange(x0, x1, dtype=float), np.arange(y0, y1, dtype=float))
    pix = np.stack([uu, vv, np.ones_like(uu)], -1)
    return pix @ kinv.T @ rot, centre  # rot.T @ (K^-1 p) for every pixel


def draw_cylinder(img: np.ndarray, depth: np.ndarray, labels: np.ndarray, label: int,
                  cam: Camera, pose: np.ndarray, xy: np.ndarray, radius: float, height: float,
                  box: np.ndarray, tex: np.ndarray) -> None:
    """Paint an upright cylinder into ``img`` in place where it is nearer than ``depth`` (its
    side and, seen from above, its top), updating ``depth`` and ``labels``."""
    h, w = img.shape
    x0, y0 = max(int(box[0]) - 1, 0), max(int(box[1]) - 1, 0)
    x1, y1 = min(int(box[0] + box[2]) + 2, w), min(int(box[1] + box[3]) + 2, h)
    if x1 <= x0 or y1 <= y0:
        return
    d, c = _rays(cam, pose, x0, y0, x1, y1)
    ox, oy = c[0] - xy[0], c[1] - xy[1]
    a = d[..., 0] ** 2 + d[..., 1] ** 2
    b = 2 * (d[..., 0] * ox + d[..., 1] * oy)
    cc = ox * ox + oy * oy - radius * radius
    disc = b * b - 4 * a * cc
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    z_side = c[2] + t_side * d[..., 2]
    side = (disc > 0) & (t_side > 0) & (z_side >= 0) & (z_side <= height)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_top = (height - c[2]) / d[..., 2]
    tx, ty = ox + t_top * d[..., 0], oy + t_top * d[..., 1]
    top = ~side & (t_top > 0) & (tx * tx + ty * ty <= radius * radius)
    t = np.where(side, t_side, np.where(top, t_top, np.inf))
    near = (side | top) & (t < depth[y0:y1, x0:x1])
    if not near.any():
        return
    px, py = ox + t * d[..., 0], oy + t * d[..., 1]
    ang = np.arctan2(np.where(near, py, 0.0), np.where(near, px, 0.0))
    map_x = np.where(side, (ang + np.pi) / (2 * np.pi) * TEX_W,
                     (px / radius + 1.0) * TEX_W / 8)
    map_y = np.where(side, (height - z_side) / TEX_RES, (py / radius + 1.0) * TEX_H / 4)
    map_x = np.nan_to_num(np.where(near, map_x, 0.0)).astype(np.float32)
    map_y = np.nan_to_num(np.where(near, map_y, 0.0)).astype(np.float32)
    painted = cv2.remap(tex, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    if top.any():  # the top is lit differently from the side
        painted = np.where(top, np.clip(painted.astype(np.int16) + 40, 0, 255),
                           painted).astype(np.uint8)
    img[y0:y1, x0:x1][near] = painted[near]
    depth[y0:y1, x0:x1][near] = t[near]
    labels[y0:y1, x0:x1][near] = label
