import math

import cv2
import numpy as np
import pytest

from roboinfant.motor.core import N_ACTIONS, MotorConfig, wheel_velocities
from roboinfant.tracker.core import TrackerConfig, grid
from roboinfant.tracker.sad import BLOCK, HALF, SEARCH
from roboinfant.world_sim import core, envs, physics
from roboinfant.world_sim.core import Camera, TrueParams, World, integrate_pose, pws_velocity


def test_eq1():
    p = TrueParams(radius_r=0.03, radius_l=0.02, wheel_base=0.5)
    v, w = pws_velocity(p, 2.0, 3.0)
    assert v == pytest.approx(0.03 + 0.03)
    assert w == pytest.approx((0.06 - 0.06) / 0.5)
    v, w = pws_velocity(p, 1.0, -1.0)
    assert v == pytest.approx(0.005) and w == pytest.approx(0.1)


def test_integrate_straight_and_turn():
    pose = integrate_pose(np.array([0.0, 0.0, math.pi / 2]), 1.0, 0.0, 0.5)
    assert pose == pytest.approx([0.0, 0.5, math.pi / 2], abs=1e-12)
    pose = integrate_pose(np.zeros(3), 0.0, 1.0, 0.5)
    assert pose == pytest.approx([0, 0, 0.5])


def _run(seed, actions):
    w = World(envs.load("empty"), seed=seed)
    mc = MotorConfig()
    frames = [w.render().tobytes()]
    for a in actions:
        w.step(*wheel_velocities(mc, a))
        frames.append(w.render().tobytes())
    return frames, w.state.pose


def test_same_seed_same_frames():
    actions = [0, 0, 4, 4, 13, 24, 7, 7]
    a, pa = _run(5, actions)
    b, pb = _run(5, actions)
    assert a == b and np.array_equal(pa, pb)
    c, _ = _run(6, actions)
    assert a[0] != c[0]  # a different seed gives different sensor noise


def test_floor_is_textured_and_seamless():
    w = World(envs.load("empty-clean"))
    img = w.render()
    assert img.std() > 15
    period = w.floor_period
    w.state.pose = np.array([period * 3, -period * 2, 0.0])
    assert np.array_equal(w.render(), img)  # the endless floor repeats exactly


def test_motor_lag_is_first_order():
    w = World(envs.load("empty-clean"))
    w.step(4.0, 4.0)
    assert 0 < w.state.wheels[0] < 4.0
    for _ in range(60):
        w.step(4.0, 4.0)
    assert w.state.wheels[0] == pytest.approx(4.0, rel=1e-6)


def test_largest_image_motion_fits_the_search_range():
    """Every action's steady-state image motion at every window stays inside +-7 px."""
    cam, params, mc = Camera(), TrueParams(), MotorConfig()
    ys, xs = grid(TrackerConfig(), cam.height, cam.width)
    pts = np.c_[xs + BLOCK / 2, ys + BLOCK / 2]
    h_inv = np.linalg.inv(cam.floor_homography(np.zeros(3)))
    q = np.c_[pts, np.ones(len(pts))] @ h_inv.T
    floor = np.c_[q[:, :2] / q[:, 2:], np.zeros(len(pts))]
    largest = 0.0
    for a in range(N_ACTIONS):
        v, w = pws_velocity(params, *wheel_velocities(mc, a))
        uv, _ = physics.project(cam, integrate_pose(np.zeros(3), v, w, 1 / 30)[None],
                                floor[None])
        uv = uv[0]
        largest = max(largest, np.abs(uv - pts).max())
    assert largest < SEARCH - HALF - 1.5  # strictly inside the +7 px edge, with margin
    assert largest > 3.0  # and the motion is visible


def test_every_drawn_room_is_valid():
    from roboinfant.world_sim import layouts
    for name in ("youth", "youth-moving", "obstacles"):
        env = envs.load(name)
        for seed in range(40):
            room = layouts.draw(env, seed)
            envs.check_layout(name, room.obstacles, room.start[:2], room.ball, 0.06)
    assert layouts.draw(envs.load("youth"), 5) == layouts.draw(envs.load("youth"), 5)


def test_padded_floor_renders_as_the_wrapped_floor():
    """The constant-border warp on the padded floor equals BORDER_WRAP on the plain one (to
    one grey level in a few pixels: the shifted map rounds differently), at any pose."""
    fast = World(envs.load("empty-clean"))
    slow = World(envs.load("empty-clean"))
    slow.texture = core.make_floor_texture(slow.env.floor_seed)
    slow._blurred = core.blurred_floor_texture(slow.env.floor_seed)
    slow._margin, slow._border = None, cv2.BORDER_WRAP
    assert fast._margin is not None and fast.floor_period == slow.floor_period
    rng = np.random.default_rng(0)
    for pose in rng.uniform([-30, -30, -7], [30, 30, 7], (40, 3)):
        fast.state.pose, slow.state.pose = pose.copy(), pose.copy()
        d = np.abs(fast.render().astype(int) - slow.render())
        assert d.max() <= 1 and np.count_nonzero(d) < 0.005 * d.size


def test_a_camera_that_sees_the_horizon_wraps_the_floor():
    cam = Camera(tilt=math.radians(20.0))  # the top rows look above the horizon
    assert core.view_margin(cam) is None
    w = World(envs.load("empty-clean"), camera=cam)
    assert w.render().shape == (cam.height, cam.width)


def test_a_kept_noise_bank_leaves_the_world_as_a_fresh_draw_would():
    env = envs.load("target")
    assert env.sensor_noise > 0
    shape = (8, Camera().height, Camera().width)
    core.noise_bank.cache_clear()
    first, state = core.noise_bank(11, env.sensor_noise, shape)
    rng = np.random.default_rng(11)  # what reset drew before banks were kept
    fresh = np.round(rng.normal(0.0, env.sensor_noise, shape)).astype(np.int16)
    assert np.array_equal(first, fresh) and not first.flags.writeable
    assert state == rng.bit_generator.state
    a, b = World(env, seed=11), World(env, seed=11)  # the second one's bank is the kept one
    assert core.noise_bank.cache_info().hits >= 2
    assert a._noise_bank is b._noise_bank
    assert a.rng.bit_generator.state == state  # as if it had drawn the bank itself
    for _ in range(12):
        a.step(0.5, 0.4)
        b.step(0.5, 0.4)
        assert np.array_equal(a.render(), b.render())
    assert a.rng.integers(1 << 30) == b.rng.integers(1 << 30)
