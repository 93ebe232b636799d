"""The robot's model of itself: the body its trainers' geometric worlds move and see by.

The paper's computer simulation (§4.2.3) was drawn by hand. Here a trainer's world moves by what
babyhood learned of this robot (each action's forward step and turn per frame, the wheels' lag,
the camera's focal length and tilt: ``egomotion.FloorGeometry``) and takes the rest from the
designer's drawing (``science.drawing``: the wheels' nominal size, which turns the learned motion
into wheel speeds, the camera's height, which turns camera heights into metres, the bumper).
Without a babyhood model it moves by the drawing alone. Never by the body world_sim renders: an
evaluation's world and the planner's are the room's truth (``WorldBody.truth``), so a policy
trained in the robot's idea of itself is measured on the body it has.
"""

from __future__ import annotations

import math

import numpy as np

from roboinfant.science import egomotion
from roboinfant.science.drawing import DRAWING, Drawing
from roboinfant.science.egomotion import FloorGeometry
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.geometric import WorldBody
from roboinfant.world_sim.physics import TrueParams

RATE = 30.0  # frames a second: the learned motions are per frame of world_sim's rate


def lag_seconds(share: float, rate: float = RATE) -> float:
    """The first-order time constant (s) that closes ``share`` of the gap per frame."""
    return -1.0 / (rate * math.log(1.0 - min(share, 1.0 - 1e-9)))


def _drawn_parts(drawing: Drawing, share: float) -> TrueParams:
    r = drawing.wheel_radius
    return TrueParams(radius_r=r, radius_l=r, wheel_base=drawing.wheel_base,
                      motor_lag=lag_seconds(share))


def drawn(drawing: Drawing = DRAWING) -> WorldBody:
    """The robot as its designer drew it: the motor's map through the drawn wheels, the drawn
    camera and the data sheet's lag."""
    from roboinfant.lab.childhood import wheel_table
    camera = Camera(focal=drawing.focal_px, height_m=drawing.camera_height,
                    tilt=math.radians(drawing.camera_tilt_deg))
    return WorldBody(wheel_table(), _drawn_parts(drawing, drawing.lag_share), camera,
                     "the designer's drawing")


def learned(geometry: FloorGeometry, drawing: Drawing = DRAWING, rate: float = RATE,
            where: str = "babyhood's model") -> WorldBody:
    """The robot as babyhood learned it: each action's step ``tau`` (camera heights) and turn
    ``rho`` (rad) per frame made wheel speeds of the drawn wheels (eq. (1) solved for them), the
    learned lag (the drawing's where none was learned) and the learned camera at the drawn
    height."""
    r, b, h = drawing.wheel_radius, drawing.wheel_base, drawing.camera_height
    v = np.asarray(geometry.tau, float) * h * rate  # m/s
    w = np.asarray(geometry.rho, float) * rate  # rad/s, left positive
    table = np.stack([(v + w * b / 2) / r, (v - w * b / 2) / r], axis=1)
    camera = Camera(focal=float(geometry.focal), height_m=h, tilt=float(geometry.tilt),
                    forward=float(geometry.forward) * h)
    return WorldBody(table, _drawn_parts(drawing, geometry.lag_or(drawing.lag_share)), camera,
                     where)


def of_model(path: str | None, drawing: Drawing = DRAWING) -> WorldBody:
    """The body a trainer moves by: learned from the babyhood model at ``path``, or the drawing
    without one (ValueError naming a file that is not a model)."""
    if not path:
        return drawn(drawing)
    return learned(egomotion.from_model(path), drawing, where=f"babyhood's model {path}")


def describe(body: WorldBody) -> str:
    """One line: whose body it is, its forward speed and turn rate at full speed ahead and on
    the spot, its lag and camera."""
    v, w = _motion(body)
    return (f"{body.source}: {v.max():.3f} m/s ahead, {np.abs(w).max():.2f} rad/s turning, lag "
            f"{body.params.motor_lag * 1000:.0f} ms, focal {body.camera.focal:.1f} px, tilt "
            f"{math.degrees(body.camera.tilt):.1f} deg")


def motion_error(body: WorldBody, truth: WorldBody) -> tuple[float, float]:
    """The largest error of each action's steady speed and of its turn rate in ``body`` beside
    ``truth``, each as a share of the truth's largest (evaluation only)."""
    (v, w), (tv, tw) = _motion(body), _motion(truth)
    return (float(np.abs(v - tv).max() / max(np.abs(tv).max(), 1e-12)),
            float(np.abs(w - tw).max() / max(np.abs(tw).max(), 1e-12)))


def _motion(body: WorldBody) -> tuple[np.ndarray, np.ndarray]:
    """Each action's steady (v, omega) under eq. (1)."""
    from roboinfant.world_sim.physics import pws_velocity
    t = body.wheel_table
    return pws_velocity(body.params, t[:, 0], t[:, 1])
