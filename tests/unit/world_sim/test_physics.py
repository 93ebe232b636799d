"""The world's physics, written once: the pixel and the geometric worlds call the same code."""

import math

import numpy as np
import pytest

from roboinfant.lab import childhood
from roboinfant.motor.core import MotorConfig
from roboinfant.world_sim import envs, layouts, physics
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import Obstacle
from roboinfant.world_sim.geometric import GeometricWorld

QUICK = MotorConfig().quick  # the motor's quick forward, rad/s


def test_integrate_straight_and_turn_many():
    poses = np.array([[0.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0]])
    out = physics.integrate(poses, np.array([1.0, 0.0]), np.array([0.0, 1.0]), 0.5)
    assert out[0] == pytest.approx([0.0, 0.5, math.pi / 2], abs=1e-12)
    assert out[1] == pytest.approx([0.0, 0.0, 0.5])


def test_eq1_and_projection_are_called_by_both_worlds(monkeypatch):
    calls = {"pws": 0, "project": 0}
    real_pws, real_project = physics.pws_velocity, physics.project

    def pws(*a):
        calls["pws"] += 1
        return real_pws(*a)

    def project(*a):
        calls["project"] += 1
        return real_project(*a)

    import roboinfant.world_sim.core as core
    import roboinfant.world_sim.geometric as geometric
    for mod in (physics, core, geometric):
        if hasattr(mod, "pws_velocity"):
            monkeypatch.setattr(mod, "pws_velocity", pws)
    monkeypatch.setattr(physics, "project", project)
    w = World(envs.load("youth"), seed=3)
    w.step(4.0, 4.0)
    w.render()
    pixel = dict(calls)
    g = GeometricWorld(2, childhood.wheel_table())
    g.reset(np.arange(2), np.array([0.5, 0.6]), np.array([0.0, 0.1]))
    g.step(np.array([0, 6]))
    g.observe()
    assert pixel["pws"] >= 1 and pixel["project"] >= 1
    assert calls["pws"] > pixel["pws"] and calls["project"] > pixel["project"]


def test_obstacles_and_ball_project_the_same_in_both_worlds():
    env = envs.load("youth")
    for seed in range(5):
        room = layouts.draw(env, seed)
        w = World(env, seed=seed)
        g = GeometricWorld(1, childhood.wheel_table(), target=env.target_spec())
        g.place(0, room.ball, room.obstacles)
        for a in (0, 0, 6, 1, 1, 5):
            w.step(*childhood.wheel_table()[a])
            g.step(np.array([a]))
        assert np.allclose(w.state.pose, g.pose[0])
        wb, ws = w.obstacle_boxes()
        gb, gs = g.obstacle_boxes()
        assert np.array_equal(ws, gs[0, :len(ws)]) and np.allclose(wb, gb[0, :len(wb)])
        u, v, d, vis = w.target_image()
        ball = g.observe()
        if vis and ball.found[0]:
            assert ball.x[0] == pytest.approx(u) and ball.size[0] == pytest.approx(d)


def test_drawn_obstacles_cover_their_boxes():
    w = World(envs.load("obstacles-fixed"), seed=0)
    w.render()
    boxes, seen = w.obstacle_boxes()
    for i in np.flatnonzero(seen):
        x, y, bw, bh = boxes[i]
        inside = w.labels[int(y):int(y + bh) + 1, int(x):int(x + bw) + 1] == i
        outside = (w.labels == i).sum() - inside.sum()
        assert inside.sum() > 0 and outside <= 0.02 * inside.sum()


def test_collision_stops_the_robot_and_is_counted_once():
    env = envs.Environment(name="wall", obstacles=(Obstacle(0.6, 0.0, 0.08, 0.3),))
    w = World(env)
    for _ in range(150):
        w.step(QUICK, QUICK)  # straight at it
    reach = physics.ROBOT_RADIUS + 0.08
    assert math.hypot(w.state.pose[0] - 0.6, w.state.pose[1]) == pytest.approx(reach, abs=2e-3)
    assert w.state.collisions == 1 and w.state.colliding[0]
    for _ in range(60):
        w.step(-QUICK, -QUICK)  # back off, then again
    assert not w.state.colliding[0]
    for _ in range(90):
        w.step(QUICK, QUICK)
    assert w.state.collisions == 2


def test_moving_obstacle_shuttles():
    xy = physics.path_positions(np.array([[1.0, 0.0]]), np.array([2]), np.array([0.05]),
                                np.array([0.1]), np.array([math.pi / 2 * 0.1 / 0.05]))
    assert xy[0] == pytest.approx([1.0, 0.1])
    w = World(envs.load("youth-moving"), seed=2)
    start = w.state.obstacles.copy()
    for _ in range(30):
        w.step(0.0, 0.0)
    assert np.abs(w.state.obstacles - start).max() > 0.01


def test_the_robot_is_one_consistent_body():
    """The wheels sit inside the bumper, and every LEM start of the pursuit task leaves the ball
    beyond touching reach and whole in view straight ahead."""
    from roboinfant.science import curriculum
    from roboinfant.world_sim.ball import TargetSpec
    from roboinfant.world_sim.camera import Camera
    from roboinfant.world_sim.physics import TrueParams
    assert TrueParams().wheel_base / 2 < physics.ROBOT_RADIUS
    reach = physics.ROBOT_RADIUS + TargetSpec().radius
    for level in range(5):
        (lo, hi), _ = curriculum.start_ranges(level, 5)
        assert reach < lo < hi
    near = np.array([[curriculum.HARD_DISTANCE[0], 0.0]])
    *_, visible = physics.ball_image(Camera(), np.zeros((1, 3)), near, TargetSpec().radius)
    assert visible[0]


def test_still_things_stay_where_they_started_in_every_shape():
    """path_positions' shortcut for still balls and obstacles keeps the general shapes."""
    start = np.random.default_rng(0).random((4, 3, 2))
    out = physics.path_positions(start, np.zeros((4, 3), int), 0.05, 0.1, np.ones((4, 1)))
    assert out.shape == (4, 3, 2) and np.array_equal(out, start)
    out[0, 0] = 9.0  # a copy, not a view of the start
    assert start[0, 0, 0] != 9.0
    one = physics.path_positions(np.array([[0.5, 0.1]]), 0, 0.03, 0.15, np.array([2.0]))
    assert one.shape == (1, 2) and np.array_equal(one, [[0.5, 0.1]])


def test_warm_up_loads_every_compiled_kernel_of_the_services():
    """A service's first step or decision must not load kernels: a lockstep world holds the
    last command when a frame's command is late (a 0.5 s first decision did that)."""
    import subprocess
    import sys
    code = (
        "import numba\n"
        "from roboinfant.learner import pursuit\n"
        "from roboinfant.world_sim import physics\n"
        "pursuit.warm_up(); physics.warm_up()\n"
        "for mod in (pursuit, physics):\n"
        "    for name, f in vars(mod).items():\n"
        "        if isinstance(f, numba.core.registry.CPUDispatcher):\n"
        "            print(name, bool(f.signatures))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    loaded = dict(line.split() for line in out.stdout.splitlines())
    # called from Python by the services' code: loaded by the warm-ups
    services = {"_situations", "_greedy", "_q_update", "eq1", "lag", "_integrate", "_touching",
                "_project", "_ball_disc"}
    # only inside kernels, or only by the trainer
    inner = {"_pose_step", "_touch", "drive", "_point_image", "_disc", "_situation",
             "_greedy_row"}
    assert set(loaded) == services | inner, "a new kernel: add it to a warm-up and here"
    assert all(loaded[name] == "True" for name in services), loaded


def test_the_planner_goes_around_a_blocker_that_a_straight_drive_hits():
    from roboinfant.world_sim import planner

    def rooms() -> GeometricWorld:
        w = GeometricWorld(2, childhood.wheel_table(), max_obstacles=1)
        w.place(0, (0.7, 0.1), (Obstacle(0.35, 0.2, 0.05, 0.3),))  # beside the straight line
        w.place(1, (0.6, 0.1), ())
        return w

    straight, hit = rooms(), np.zeros(2, bool)
    for _ in range(300):
        hit |= straight.step(np.zeros(2, int))  # both wheels quick forward
    assert hit.tolist() == [True, False]
    success, collided, frames = planner.run(rooms(), 300)
    assert success.all() and not collided.any()
    assert frames[0] > frames[1]  # the detour is longer


def test_holding_an_action_in_one_call_equals_stepping_frame_by_frame():
    from roboinfant.learner import pursuit
    from roboinfant.world_sim.ball import TargetSpec
    rng = np.random.default_rng(4)

    def world() -> GeometricWorld:  # the same 64 starts each time
        starts = np.random.default_rng(1)
        w = GeometricWorld(64, childhood.wheel_table(), target=TargetSpec(motion="circle"))
        w.reset(np.arange(64), starts.uniform(0.3, 0.8, 64), starts.uniform(-0.5, 0.5, 64))
        return w

    fast, slow = world(), world()
    slow.hold = None  # no compiled hold: pursuit.hold steps it frame by frame
    touches = 0
    for _ in range(40):
        actions, active = rng.integers(0, 25, 64), rng.random(64) < 0.9
        actions[:16] = 0  # a quarter drive straight at the ball's side of the room
        a = pursuit.hold(fast, actions, 4, active)
        touches += int(a[0].sum())
        b = pursuit.hold(slow, actions, 4, active)
        assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
        assert np.array_equal(fast.pose, slow.pose) and np.array_equal(fast.t, slow.t)
        assert np.array_equal(fast.wheels, slow.wheels)
    assert touches > 0  # contact within a hold was compared too
