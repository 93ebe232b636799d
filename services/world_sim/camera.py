"""The robot's one eye: a pinhole camera on the axle centre, tilted down at the floor."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH


@dataclass(frozen=True)
class Camera:
    """A pinhole camera on the robot's axle centre, tilted down at the floor."""

    width: int = CAMERA_WIDTH
    height: int = CAMERA_HEIGHT
    focal: float = 200.0  # px
    height_m: float = 0.25  # camera height above the floor, m
    tilt: float = math.radians(40.0)  # pitch below the horizon, rad
    forward: float = 0.0  # camera offset ahead of the axle, m

    def intrinsics(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K."""
        return np.array([[self.focal, 0.0, (self.width - 1) / 2],
                         [0.0, self.focal, (self.height - 1) / 2],
                         [0.0, 0.0, 1.0]])

    def extrinsics(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World-to-camera rotation R and camera centre C for robot pose (x, y, theta)."""
        x, y, th = pose
        f = np.array([math.cos(th), math.sin(th), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        right = np.array([math.sin(th), -math.cos(th), 0.0])
        s, c = math.sin(self.tilt), math.cos(self.tilt)
        zc = c * f - s * up
        yc = -(s * f + c * up)
        rot = np.stack([right, yc, zc])
        centre = np.array([x, y, self.height_m]) + self.forward * f
        return rot, centre

    def floor_homography(self, pose: np.ndarray) -> np.ndarray:
        """Homography from floor (x, y, 1) to image pixels."""
        rot, centre = self.extrinsics(pose)
        h = np.column_stack([rot[:, 0], rot[:, 1], -rot @ centre])
        return self.intrinsics() @ h
