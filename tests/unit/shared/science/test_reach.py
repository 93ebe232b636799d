"""The bumper's reach from the ball's image at each contact: the ball seen as a sphere on the
floor gives its centre and radius in camera heights; the reach is the centre's distance less
the radius, the median over the contacts; too few or implausible readings teach nothing."""

import math

import numpy as np
import pytest

from roboinfant.science import reach
from roboinfant.science.egomotion import FloorGeometry


def _geometry(forward: float = 0.0, tilt_deg: float = 40.0, focal: float = 200.0
              ) -> FloorGeometry:
    return FloorGeometry(focal, math.radians(tilt_deg), 160.0, 120.0, np.zeros(25),
                         np.zeros(25), 0.0, forward=forward)


def _image_of_ball(g: FloorGeometry, x: float, y: float, r: float) -> tuple[float, float, float]:
    """Where a ball of radius r (camera heights) resting at floor point (x, y) appears: its
    centre's projection and the diameter its half-angle spans at the focal length."""
    u, v = g.project(np.array(x), np.array(y), np.array(r))
    dist = math.dist((g.forward, 0.0, 1.0), (x, y, r))  # from the camera to the ball's centre
    return float(u), float(v), float(2 * g.focal * math.tan(math.asin(r / dist)))


@pytest.mark.parametrize("forward, tilt", [(0.0, 40.0), (0.12, 46.0), (-0.1, 33.0)])
def test_a_ball_on_the_floor_is_placed_and_sized_from_its_image(forward, tilt):
    g = _geometry(forward, tilt)
    x, r = 1.06, 0.24
    u, v, size = _image_of_ball(g, x, 0.0, r)  # on the image's centre column
    centre, radius = reach.ball_sighting(g, u, v, size)
    assert centre == pytest.approx([x, 0.0], abs=1e-6)
    assert radius == pytest.approx(r, abs=1e-6)
    # off the centre column the half-angle read from the image is a little off: within 3 %
    u, v, size = _image_of_ball(g, 1.0, 0.45, r)
    centre, radius = reach.ball_sighting(g, u, v, size)
    assert math.hypot(*centre) == pytest.approx(math.hypot(1.0, 0.45), rel=0.03)
    assert radius == pytest.approx(r, rel=0.03)


def test_above_the_horizon_or_without_a_size_there_is_no_ball():
    g = _geometry()
    centre, radius = reach.ball_sighting(g, 160.0, -400.0, 10.0)  # far above the horizon
    assert np.isnan(centre).all() and math.isnan(radius)
    assert np.isnan(reach.ball_sighting(g, 160.0, 150.0, 0.0)[0]).all()


def test_the_reach_is_the_median_contact_and_too_few_or_implausible_teach_nothing():
    g = _geometry(0.05)
    bumper, r = 0.84, 0.24
    seen = [_image_of_ball(g, bumper + r + dx, 0.0, r) for dx in (-0.01, 0.0, 0.01, 0.3)]
    value, used = reach.bumper_reach(g, np.array(seen))
    assert used == 4 and value == pytest.approx(bumper + 0.005, abs=1e-3)  # the outlier: no pull
    value, used = reach.bumper_reach(g, np.array(seen[:2] + [(np.nan, 1.0, 5.0)]))
    assert used == 2 and math.isnan(value)  # fewer than MIN_CONTACTS readable
    far = [_image_of_ball(g, 4.0 + 0.24, 0.0, 0.24)] * 3  # a reach of 4 camera heights
    assert math.isnan(reach.bumper_reach(g, np.array(far))[0])
    assert math.isnan(reach.bumper_reach(g, np.zeros((0, 3)))[0])
