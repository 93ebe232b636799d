"""The robot as its designer drew it: what a behaviour may take as known without learning it.

Not the body world_sim renders and moves (``world_sim.body``, the environment's ``[body]``):
a drawing is nominal, and where the body differs the robot learns the difference in babyhood
(the camera's tilt and focal length, each action's motion, the wheels' lag) or lives with it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Drawing:
    """Both wheels' nominal radius and the wheel base (m), the bumper's radius (m), the
    camera's height as drawn (m), its lens and mount as specified (focal length, px; tilt below
    the horizon, degrees) and the motors' lag as the share of the gap to a new speed closed per
    frame at 30 frames a second (the data sheet's; babyhood learns each of the last three)."""

    wheel_radius: float = 0.03
    wheel_base: float = 0.40
    bumper_radius: float = 0.21
    camera_height: float = 0.25
    focal_px: float = 200.0
    camera_tilt_deg: float = 40.0
    lag_share: float = 0.45

    @property
    def footprint(self) -> float:
        """The bumper's radius in camera heights, the unit the floor geometry is learned in."""
        return self.bumper_radius / self.camera_height


DRAWING = Drawing()
