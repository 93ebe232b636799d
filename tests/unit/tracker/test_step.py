"""The tracker's step on rendered frames: the operator's pointing in a frame selects the target,
a new episode forgets it, a malformed pointing is a complaint (never an exception), and the
outputs go in their order, carrying the frame's episode and events."""

import numpy as np

from roboinfant.messages import msgs
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.tracker.core import TrackerConfig
from roboinfant.tracker.step import TrackerStep
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World

NO_BOX = np.zeros(0, np.float32)


def frame(world: World, k: int, episode: int = 0, box=None, action: int = -1,
          contact: bool = False) -> msgs.Frame:
    return msgs.Frame(t=float(world.state.t), seq=0, frame_seq=k, episode=episode,
                      image=world.render(), action=action, held=False, pointed=box is not None,
                      box=NO_BOX if box is None else np.asarray(box, np.float32),
                      contact=contact, collision=False)


def test_the_pointing_selects_the_target_and_a_new_episode_forgets_it():
    w = World(envs.load("target"), seed=0)
    w.reset((0, 0, 0), (0.6, 0.1))
    step = TrackerStep(TrackerConfig())
    assert step.outputs == ("tracker/target", "tracker/flow")  # no model: no obstacles
    before = step(frame(w, 0))
    assert not before.target.found  # nobody has pointed yet
    u, v, d, _ = w.target_image()
    seen = step(frame(w, 1, box=(u - d / 2, v - d / 2, d, d)))
    assert seen.target.found and abs(seen.target.x - u) <= 3 and seen.target.pointed
    assert [s for s, _ in seen.messages()] == ["tracker/target", "tracker/flow"]
    w.step(*wheel_velocities(MotorConfig(), 0))
    moved = step(frame(w, 2, action=0, contact=True))
    assert moved.target.found and moved.target.contact and moved.flow.valid.any()
    again = step(frame(w, 3, episode=1))  # a new episode: wait for the operator again
    assert not again.target.found and again.target.episode == 1
    assert not again.flow.valid.any()  # no flow across episodes


def test_a_malformed_pointing_is_a_complaint_and_the_target_stays_unseen():
    w = World(envs.load("target"), seed=0)
    step = TrackerStep(TrackerConfig())
    bad = step(frame(w, 0, box=(1.0, 2.0, 3.0)))
    assert [kind for kind, _ in bad.complaints] == ["operator"] and not bad.target.found
    off = step(frame(w, 0, episode=1, box=(-50.0, -50.0, 20.0, 20.0)))
    assert [kind for kind, _ in off.complaints] == ["select"] and not off.target.found
    unseen = step(frame(w, 0, episode=2, box=()))  # pointed, but the ball is not in view
    assert unseen.complaints == () and not unseen.target.found and unseen.target.pointed


def test_the_obstacle_candidates_carry_their_windows_within_their_boxes(sensorimotor_file):
    """What the lab's figure of the candidates reads (tracker/obstacles' ``windows``): the
    centres of the windows whose flow differs, each inside one of the frame's boxes."""
    w = World(envs.load("obstacles"), seed=2)
    step = TrackerStep(TrackerConfig(model=sensorimotor_file))
    assert step.outputs[-1] == "tracker/obstacles"
    most = None
    for k in range(40):
        out = step(frame(w, k, action=-1 if k == 0 else 0))
        c = out.obstacles
        assert c.windows.dtype == np.float32 and c.windows.shape[1:] == (2,)
        if most is None or len(c.windows) > len(most.windows):
            most = c
        w.step(*wheel_velocities(MotorConfig(), 0))
    assert len(most.windows) >= 2 and len(most.boxes) >= 1
    x, y = most.windows[:, 0:1], most.windows[:, 1:2]
    b = most.boxes
    inside = (x >= b[:, 0] - 4) & (x <= b[:, 0] + b[:, 2] + 4) & (y >= b[:, 1] - 4) & (
        y <= b[:, 1] + b[:, 3] + 4)
    assert inside.any(axis=1).mean() >= 0.9  # the boxes group the windows (held boxes aside)
    back = msgs.decode(msgs.encode(most))
    assert np.array_equal(back.windows, most.windows)


def test_the_floor_sightings_go_out_on_tracker_obstacles_and_are_emptied_each_frame(
        sensorimotor_file):
    """``sighted``: the frame's own floor sightings (what detection_study reads), never those
    of an earlier frame; x ahead of the robot, a positive radius."""
    w = World(envs.load("obstacles"), seed=1)
    step = TrackerStep(TrackerConfig(model=sensorimotor_file))
    counts = []
    for k in range(60):
        c = step(frame(w, k, action=-1 if k == 0 else 0)).obstacles
        assert c.sighted.dtype == np.float32 and c.sighted.shape[1:] == (3,)
        counts.append(len(c.sighted))
        if len(c.sighted):
            assert (c.sighted[:, 0] > 0).all() and (c.sighted[:, 2] > 0).all()
        w.step(*wheel_velocities(MotorConfig(), 0))
    assert sum(counts) > 0 and 0 in counts[1:]  # sighted on some frames, not carried over
