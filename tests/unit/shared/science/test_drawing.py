"""The designer's drawing is what the behaviours take as known: the detour's footprint and the
motor's nominal wheels come from it, not from the body world_sim moves."""

from roboinfant.learner.detour import DetourConfig
from roboinfant.motor.core import MotorConfig
from roboinfant.science.drawing import DRAWING, Drawing


def test_the_footprint_is_the_drawn_bumper_in_drawn_camera_heights():
    assert Drawing(bumper_radius=0.2, camera_height=0.25).footprint == 0.8
    assert DetourConfig().footprint == DRAWING.footprint
    assert (MotorConfig().wheel_radius, MotorConfig().wheel_base) == (DRAWING.wheel_radius,
                                                                      DRAWING.wheel_base)

