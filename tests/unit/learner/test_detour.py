"""The committed detour: it takes control when a remembered obstacle is in the way, keeps its
side while the obstacle is beside, and gives control back once it is behind."""

import dataclasses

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


def test_obstacles_closer_than_the_robots_width_are_one_wall():
    from roboinfant.learner.detour import walls
    fp = 0.84
    xy = np.array([[1.5, 0.9], [1.7, -0.6], [1.7, -2.1], [4.0, 3.0]])
    r = np.full(4, 0.2)
    # gaps: 0-1 1.11 and 1-2 1.10 (< 1.68, the robot's width), 3 far from all
    assert walls(xy, r, fp, 0.0).tolist() == [0, 0, 0, 3]  # 0 and 2 joined through 1
    assert walls(xy, r, 0.5, 0.0).tolist() == [0, 1, 2, 3]  # a narrower robot fits through
    assert walls(xy, r, 0.5, 0.2).tolist() == [0, 0, 0, 3]  # squeeze widens what is no way
    assert walls(xy[:1], r[:1], fp, 0.0).tolist() == [0]


def _gate(d: Detour, geometry, a_xy, b_xy, ball=(3.0, 0.2)):
    u, v, size = _ball_px(geometry, *ball)
    mem = np.array([[*a_xy, 0.2, 0], [*b_xy, 0.2, 0]], float)
    return mem, d.decide(mem, np.zeros(2), True, u, v, size, 0)


def test_a_gate_narrower_than_the_robot_is_gone_round_outside(geometry):
    """Seen in development rooms 101 and 153 of today's body: the blocker and a second
    obstacle left a gap narrower than the robot. The detour went round the blocker on the side
    away from its offset, into the gap, where the second one blocked it, and it stood there
    to the end of the room. It now goes round both, outside the one whose tangent turns
    least (here the right one), and keeps that side while either is in the way."""
    d = Detour(DetourConfig(), geometry)
    _, (a, active) = _gate(d, geometry, (1.5, 0.9), (1.7, -0.6))
    assert active and d.side == -1
    assert np.allclose(d.around, [1.7, -0.6])  # outside the right one, not between them
    assert geometry.rho[a] < 0
    # mirrored, it goes outside the left one
    d = Detour(DetourConfig(), geometry)
    _, (a, active) = _gate(d, geometry, (1.7, 0.6), (1.5, -0.9), ball=(3.0, -0.2))
    assert active and d.side == 1 and np.allclose(d.around, [1.7, 0.6])
    # a gap the robot fits through: the nearer obstacle is gone round on its far side, into
    # the gap, as before
    d = Detour(DetourConfig(footprint=0.3), dataclasses.replace(geometry, reach=0.3))
    _, (a, active) = _gate(d, geometry, (1.5, 0.9), (1.7, -0.6))
    assert active and d.side == -1 and np.allclose(d.around, [1.5, 0.9])


def test_the_same_wall_met_again_soon_keeps_its_side(geometry):
    """A detour ends once no member of its wall is ahead of the axle and in the way; pursuit
    then turns back to the ball and meets the wall again. Within keep_side decisions the
    detour goes round it on the side it had (before, it chose afresh from where it stood and
    turned back into the gap); after them it chooses afresh."""
    cfg = DetourConfig()
    for age, side in ((0, 1), (cfg.keep_side - 1, 1), (cfg.keep_side, -1)):
        d = Detour(cfg, geometry)
        d.passed, d.passed_side, d.passed_age = np.array([1.7, -0.5]), 1, age
        _gate(d, geometry, (1.5, 0.9), (1.7, -0.6))
        assert d.side == side, age
    # the side and the wall it belongs to are carried with the robot's motion, decision by
    # decision, and the age counts decisions
    d = Detour(cfg, geometry)
    d.passed, d.passed_side, d.passed_age = np.array([1.0, 0.0]), 1, 0
    d.moved(0, 4)
    assert d.passed_age == 1 and d.passed[0] < 1.0 - 3 * geometry.tau[0]
    # a detour that ends leaves its wall behind as passed
    d = Detour(cfg, geometry)
    _gate(d, geometry, (1.5, 0.9), (1.7, -0.6))
    assert d.passed is None and d.side == -1
    gone = np.array([[-0.5, 1.4, 0.2, 9], [-0.3, -1.2, 0.2, 9]], float)  # behind the axle
    d.around = np.array([-0.2, -1.1])  # where the committed one was carried to
    assert d.decide(gone, np.zeros(2), False, 0, 0, 0, 10) == (10, False)
    assert d.passed is not None and d.passed_side == -1 and d.passed_age == 0
