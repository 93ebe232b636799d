import math

import cv2
import numpy as np
import pytest

from roboinfant.motor.core import N_ACTIONS, MotorConfig, wheel_velocities
from roboinfant.tracker.core import TrackerConfig, grid
from roboinfant.tracker.sad import BLOCK, HALF, SEARCH
from roboinfant.world_sim import ball as tgt
from roboinfant.world_sim import core, envs, exposure, physics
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


def test_environment_files(tmp_path):
    p = tmp_path / "room.toml"
    p.write_text('sensor_noise = 1.0\nstart_pose = [1, 2, 0.5]\n')
    env = envs.load(str(p))
    assert env.name == "room" and env.start_pose == (1.0, 2.0, 0.5)
    p.write_text("bogus = 1\n")
    with pytest.raises(ValueError, match="unknown environment fields: bogus"):
        envs.load(str(p))
    with pytest.raises(ValueError, match="no environment preset or file"):
        envs.load("nowhere")


@pytest.mark.parametrize("body, message", [
    ("[[obstacles]]\nx = 0.5\ny = 0.0\n[[obstacles]]\nx = 0.55\ny = 0.02\n", "overlap"),
    ("start_pose = [0.5, 0.0, 0.0]\n[[obstacles]]\nx = 0.6\ny = 0.0\n", "start .* inside"),
    ('target = "still"\ntarget_start = [0.8, 0.0]\n[[obstacles]]\nx = 0.82\ny = 0.0\n',
     "ball .* inside obstacle 0"),
    ("[[obstacles]]\nx = 0.5\ny = 0.0\nheight = 0.9\n", "height 0.9 outside"),
    ("[[obstacles]]\nx = 0.5\n", "needs x and y"),
    ("[[obstacles]]\nx = 0.5\ny = 0.0\ncolour = 3\n", "unknown fields colour"),
    ('obstacles = "many"\n', "list of tables"),
    ('[[obstacles]]\nx = 0.6\ny = 0.0\nmotion = "shuttle"\nspeed = 0.05\npath_radius = 0.3\n'
     "[[obstacles]]\nx = 0.6\ny = 0.25\nradius = 0.05\n",
     r"obstacles 0 and 1 run into each other on their paths \(at t = \d"),
    ('target = "circle"\ntarget_start = [0.6, 0.0]\n[[obstacles]]\nx = 0.45\ny = 0.15\n',
     "the ball and obstacle 0 run into each other on their paths"),
])
def test_bad_obstacle_files_are_named(tmp_path, body, message):
    p = tmp_path / "room.toml"
    p.write_text(body)
    with pytest.raises(ValueError, match=f"environment room: .*{message}"):
        envs.load(str(p))


@pytest.mark.parametrize("body, message", [
    ('{"sensor_noise": true}', "sensor_noise must be a number, not True"),
    ('{"floor_seed": "x"}', "floor_seed must be a number, not 'x'"),
    ('{"floor_seed": 1.5}', "floor_seed must be a whole number, not 1.5"),
    ('{"floor_seed": -1}', r"floor_seed outside \[0, 2\*\*32\)"),
    ('{"target_speed": "fast"}', "target_speed must be a number"),
    ('{"target_speed": 3}', "target_speed outside"),
    ('{"lighting_drift": null}', "lighting_drift must be a number, not None"),
    ('{"sensor_noise": NaN}', "sensor_noise must be finite"),
    ('{"sensor_noise": 1' + "0" * 400 + '}', r"sensor_noise must be finite, not 1000+\.\.\.$"),
    ('{"start_pose": 5}', "start_pose must be a list of 3 numbers, not 5"),
    ('{"start_pose": [1, 2]}', "start_pose must be a list of 3 numbers"),
    ('{"target_start": [0.5, "a"]}', r"target_start\[1\] must be a number"),
    ('{"target": 3}', "target must be a string, not 3"),
    ('{"obstacles": [{"x": true, "y": 0}]}', "obstacle 0: x must be a number, not True"),
    ('{"obstacles": [{"x": 0.5, "y": 0, "motion": 1}]}', "obstacle 0: motion must be a string"),
])
def test_environment_fields_of_the_wrong_kind_are_named(tmp_path, body, message):
    """A value of the wrong kind is refused by its field's name when the file is read, not
    taken as it is (a bool as a number, a string as a speed) to fail in the world later."""
    p = tmp_path / "room.json"
    p.write_text(body)
    with pytest.raises(ValueError, match=f"^environment room: {message}"):
        envs.load(str(p))


def test_obstacle_file_loads(tmp_path):
    p = tmp_path / "room.toml"
    p.write_text('target = "still"\ntarget_start = [0.8, 0.0]\n'
                 '[[obstacles]]\nx = 0.5\ny = 0.15\nradius = 0.05\nheight = 0.3\n'
                 '[[obstacles]]\nx = 0.9\ny = -0.4\nmotion = "shuttle"\nspeed = 0.04\n')
    env = envs.load(str(p))
    assert len(env.obstacles) == 2 and env.obstacles[1].motion == "shuttle"
    w = World(env)
    w.render()
    assert (w.labels == 0).any() and (w.labels == -2).any()  # obstacle 0 and the ball in view


def test_every_drawn_room_is_valid():
    from roboinfant.world_sim import layouts
    for name in ("youth", "youth-moving", "obstacles"):
        env = envs.load(name)
        for seed in range(40):
            room = layouts.draw(env, seed)
            envs.check_layout(name, room.obstacles, room.start[:2], room.ball, 0.06)
    assert layouts.draw(envs.load("youth"), 5) == layouts.draw(envs.load("youth"), 5)


def test_too_many_obstacles_are_named(tmp_path):
    p = tmp_path / "crowd.toml"
    p.write_text("".join(f"[[obstacles]]\nx = {0.5 + 0.3 * i}\ny = 3.0\nradius = 0.05\n"
                         for i in range(40)))
    with pytest.raises(ValueError, match="40 obstacles, at most 32"):
        envs.load(str(p))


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


def test_compiled_image_touches_equal_the_numpy_expressions():
    """The far rows' blend and the sensor (gain, noise, clip) equal, bit for bit, the numpy
    expressions they replaced: random images, every weight of the camera, gains around 1."""
    rng = np.random.default_rng(4)
    far = core.far_weights(Camera())
    top = int(np.count_nonzero(far[:, 0] > 0))
    weights = [far, rng.random((240, 1), np.float32), np.zeros((240, 1), np.float32),
               np.ones((240, 1), np.float32)]
    for wgt in weights:
        img = rng.integers(0, 256, (240, 320), dtype=np.uint8)
        blur = rng.integers(0, 256, (top, 320), dtype=np.uint8)
        want = img.copy()
        want[:top] = (img[:top] * (1 - wgt[:top]) + blur * wgt[:top] + 0.5).astype(np.uint8)
        exposure.blend_far(img, blur, wgt)
        assert np.array_equal(img, want)
    bank = np.round(rng.normal(0.0, 40.0, (240, 320))).astype(np.int16)  # reaches both clips
    for gain in (1.0, 0.93, 1.0 + 1e-9, 1.17):
        for noise in (None, bank):
            img = rng.integers(0, 256, (240, 320), dtype=np.uint8)
            out = img.astype(np.int16)
            if gain != 1.0:
                out = (out * gain).astype(np.int16)
            if noise is not None:
                out += noise
            assert np.array_equal(exposure.sensor(img, gain, noise),
                                  np.clip(out, 0, 255).astype(np.uint8))


def test_the_ball_drawn_from_kept_patches_is_the_ball_drawn_afresh():
    tex = tgt.ball_texture()
    cache: dict = {}
    for k in range(40):  # sizes that come back, more of them than the cache keeps
        d, u, v = 10.0 + (k * 7) % 23, 40.0 + 6 * k, 120.0 - k
        a, b = np.zeros((240, 320), np.uint8), np.zeros((240, 320), np.uint8)
        pa, pb = tgt.draw_ball(a, tex, u, v, d), tgt.draw_ball(b, tex, u, v, d, cache)
        assert np.array_equal(a, b) and np.array_equal(pa, pb)
        assert len(cache) <= tgt.PATCHES_KEPT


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
