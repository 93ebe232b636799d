"""The committed detour: it takes control when a remembered obstacle is in the way, keeps its
side while the obstacle is beside, and gives control back once it is behind."""

import numpy as np
import pytest

from roboinfant.learner.detour import Detour, DetourConfig
from roboinfant.science import egomotion
from roboinfant.science.actions import STOP_ACTION


@pytest.fixture(scope="module")
def geometry(sensorimotor_file):
    return egomotion.from_model(sensorimotor_file)


def _ball_px(geometry, x, y, r=0.16):
    """The image centre and diameter of a ball of radius r (camera heights) on the floor."""
    u, v = geometry.project(np.array(x), np.array(y), np.array(r))
    depth = np.cos(geometry.tilt) * x + np.sin(geometry.tilt) * (1 - r)
    return float(u), float(v), float(2 * r * geometry.focal / depth)


def test_nothing_in_the_way_leaves_pursuit_in_control(geometry):
    d = Detour(DetourConfig(), geometry)
    u, v, size = _ball_px(geometry, 3.0, 0.0)
    assert d.decide(np.zeros((0, 4)), np.zeros(2), True, u, v, size, 7) == (7, False)
    beside = np.array([[1.5, 2.5, 0.2, 0]], float)  # well off the way
    assert d.decide(beside, np.zeros(2), True, u, v, size, 7) == (7, False)


def test_an_obstacle_in_the_way_is_passed_on_the_far_side_and_the_side_is_kept(geometry):
    d = Detour(DetourConfig(), geometry)
    u, v, size = _ball_px(geometry, 3.0, 0.0)
    mem = np.array([[1.6, 0.3, 0.2, 0]], float)  # a little left of the line to the ball
    a, active = d.decide(mem, np.zeros(2), True, u, v, size, 0)
    assert active and d.side == -1  # go right, away from its offset
    assert geometry.rho[a] < 0  # turning right
    # later the obstacle lies to the left, seen no more: the side holds though the way
    # straight to the ball would now be the other side's
    mem2 = np.array([[0.6, 1.2, 0.2, 30]], float)
    a, active = d.decide(mem2, np.array([geometry.tau[0], 0.0]), False, 0, 0, 0, 10)
    assert active and d.side == -1
    mem3 = np.array([[-0.3, 1.3, 0.2, 60]], float)  # behind the axle: control goes back
    assert d.decide(mem3, np.zeros(2), False, 0, 0, 0, 10) == (10, False)


def test_a_way_round_blocked_by_a_second_obstacle_goes_round_that_one_first(geometry):
    """Seen in development room 100 through pixels: committed to an obstacle ahead-left, the
    robot's tangent pointed straight at a second obstacle just ahead, every action that moves
    would touch it, and it stood still for 800 frames. It now goes round the nearer one."""
    d = Detour(DetourConfig(), geometry)
    u, v, size = _ball_px(geometry, 2.47, 1.61)
    mem = np.array([[1.88, 1.14, 0.11, 0], [1.14, -0.01, 0.14, 0]], float)
    d.around, d.side = np.array([1.88, 1.14]), -1
    d.target, d.ball_r = np.array([2.47, 1.61]), 0.16
    a, active = d.decide(mem, np.zeros(2), True, u, v, size, 15)
    assert active and a != STOP_ACTION  # it moves
    assert np.allclose(d.around, [1.14, -0.01])  # round the one in its way first


def test_the_ball_itself_is_no_obstacle(geometry):
    d = Detour(DetourConfig(), geometry)
    u, v, size = _ball_px(geometry, 2.5, 0.0)
    on_ball = np.array([[2.55, 0.0, 0.15, 0]], float)  # the ball seen moving like an obstacle
    assert d.decide(on_ball, np.zeros(2), True, u, v, size, 0) == (0, False)


def test_the_prediction_takes_the_lag_babyhood_learned_else_the_drawings(geometry, monkeypatch):
    """The detour's paths lag as babyhood learned (the model file's lag_gain); a model without
    one falls back on the drawing's DetourConfig.lag_gain."""
    import dataclasses

    from roboinfant.learner import detour as detour_mod
    seen: list[float] = []
    real = detour_mod.paths
    monkeypatch.setattr(detour_mod, "paths", lambda g, m, n, lag: seen.append(lag) or real(
        g, m, n, lag))
    u, v, size = _ball_px(geometry, 3.0, 0.0)
    mem = np.array([[1.6, 0.3, 0.2, 0]], float)
    Detour(DetourConfig(lag_gain=0.45), dataclasses.replace(geometry, lag_gain=0.28)).decide(
        mem, np.zeros(2), True, u, v, size, 0)
    Detour(DetourConfig(lag_gain=0.45), dataclasses.replace(geometry, lag_gain=float("nan"))
           ).decide(mem, np.zeros(2), True, u, v, size, 0)
    assert seen == [0.28, 0.45]
