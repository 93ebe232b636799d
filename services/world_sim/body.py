"""The robot's body, as world_sim renders and moves it: the environment file's ``[body]`` table.

Every key is optional, its default today's body. Only world_sim reads it (and the planner
yardstick, which reads the truth); the robot is told nothing of it and learns what it needs in
babyhood.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.physics import TrueParams

NOMINAL_PARAMS, NOMINAL_CAMERA = TrueParams(), Camera()

# key: (low, high, unit) -- what a body may be
RANGES = {
    "radius_right": (0.01, 0.1, "m"),
    "radius_left": (0.01, 0.1, "m"),
    "wheel_base": (0.1, 1.0, "m"),
    "motor_lag": (0.005, 0.5, "s"),
    "camera_height": (0.05, 1.0, "m"),
    "camera_tilt_deg": (5.0, 85.0, "degrees"),
    "focal_px": (50.0, 2000.0, "px"),
    "camera_forward": (-0.3, 0.3, "m"),
}


@dataclass(frozen=True)
class Body:
    """Each wheel's radius (m), the wheel base (m), the motors' first-order lag (s), the
    camera's height (m), tilt below the horizon (degrees), focal length (px) and offset ahead
    of the axle (m)."""

    radius_right: float = NOMINAL_PARAMS.radius_r
    radius_left: float = NOMINAL_PARAMS.radius_l
    wheel_base: float = NOMINAL_PARAMS.wheel_base
    motor_lag: float = NOMINAL_PARAMS.motor_lag
    camera_height: float = NOMINAL_CAMERA.height_m
    camera_tilt_deg: float = math.degrees(NOMINAL_CAMERA.tilt)
    focal_px: float = NOMINAL_CAMERA.focal
    camera_forward: float = NOMINAL_CAMERA.forward

    def validate(self, where: str) -> None:
        """ValueError naming the first value out of its range."""
        for key, (lo, hi, unit) in RANGES.items():
            value = getattr(self, key)
            if not (math.isfinite(value) and lo <= value <= hi):
                raise ValueError(f"{where}: body.{key} {value:g} outside [{lo:g}, {hi:g}] {unit}")

    def params(self) -> TrueParams:
        """The wheels and motors, as eq. (1) and the lag take them."""
        return TrueParams(radius_r=self.radius_right, radius_l=self.radius_left,
                          wheel_base=self.wheel_base, motor_lag=self.motor_lag)

    def camera(self) -> Camera:
        """The camera, as the renderer takes it."""
        return Camera(focal=self.focal_px, height_m=self.camera_height,
                      tilt=math.radians(self.camera_tilt_deg), forward=self.camera_forward)

    def describe(self) -> str:
        """One line: every key and its value, those that differ from today's body marked *."""
        nominal = Body()
        return " ".join(f"{k}={getattr(self, k):g}" + ("*" if getattr(self, k) != getattr(
            nominal, k) else "") for k in RANGES)
