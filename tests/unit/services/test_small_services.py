import dataclasses

import numpy as np
import pytest

from roboinfant import msgs
from roboinfant.arbiter import node as arbiter_node
from roboinfant.arbiter.core import STOP_ACTION, ArbiterConfig, Subsumption
from roboinfant.learner import node as learner_node
from roboinfant.learner.babble import Babbler
from roboinfant.learner.settings import LearnerConfig
from roboinfant.motor import node as motor_node
from roboinfant.motor.core import MotorConfig, split_action, watchdog_expired, wheel_velocities
from roboinfant.testing import FakeNode
from roboinfant.world_sim import node as sim_node
from roboinfant.world_sim.settings import WorldSimConfig

Z = np.zeros(25, np.float32)


def test_action_index_is_5r_plus_l():
    assert split_action(0) == (0, 0) and split_action(24) == (4, 4)
    assert split_action(5 * 1 + 3) == (1, 3)
    mc = MotorConfig(quick=4, slow=2)
    assert wheel_velocities(mc, 5 * 0 + 4) == (4, -4)  # right quick forward, left quick back
    assert wheel_velocities(mc, STOP_ACTION) == (0, 0)
    with pytest.raises(ValueError):
        split_action(25)


def test_watchdog():
    assert watchdog_expired(None, 1.0, 0.25)
    assert not watchdog_expired(1.0, 1.2, 0.25)
    assert watchdog_expired(1.0, 1.3, 0.25)


def test_babbler_holds_and_is_seeded():
    a = [Babbler(hold=3, seed=1).next_action() for _ in range(1)]
    b1 = Babbler(hold=3, seed=1)
    seq = [b1.next_action() for _ in range(30)]
    assert seq[:3] == [seq[0]] * 3 and a[0] == seq[0]
    assert len(set(seq)) > 3
    b2 = Babbler(hold=3, seed=1)
    assert [b2.next_action() for _ in range(30)] == seq


def test_subsumption_priority():
    s = Subsumption(("avoid", "pursuit"))
    assert s.propose("pursuit", 0, 3, True, 0.0) is None  # waits for avoid
    d = s.propose("avoid", 0, 7, False, 0.0)
    assert (d.action, d.source) == (3, "pursuit")
    d = s.propose("avoid", 1, 9, True, 0.0)
    assert (d.action, d.source) == (9, "avoid")
    assert s.propose("pursuit", 1, 3, True, 0.0) is None  # already decided
    s.propose("avoid", 2, 1, False, 0.0)
    d = s.propose("pursuit", 2, 1, False, 0.0)
    assert (d.action, d.source) == (STOP_ACTION, "none")


def test_chain_through_fake_nodes():
    """learner -> arbiter -> motor, each through its real node code, frame_seq kept."""
    learner, arbiter, motor = FakeNode("learner"), FakeNode("arbiter"), FakeNode("motor")
    learner_node.setup(learner, LearnerConfig(hold=2, seed=0))
    arbiter_node.setup(arbiter, ArbiterConfig())
    motor_node.setup(motor, MotorConfig())
    flow = msgs.FlowField(t=0.1, seq=0, frame_seq=41, vectors=np.zeros((7, 7, 2), np.float32),
                          sad=np.zeros((7, 7), np.int32), valid=np.zeros((7, 7), bool),
                          centers=np.zeros((7, 7, 2), np.float32))
    learner.feed("tracker/flow", flow)
    arbiter.feed("behavior/babble", learner.sent["behavior/babble"][-1])
    motor.feed("arbiter/action", arbiter.sent["arbiter/action"][-1])
    cmd = motor.sent["motor/wheels"][-1]
    assert cmd.frame_seq == 41
    assert (cmd.omega_r, cmd.omega_l) == wheel_velocities(MotorConfig(),
                                                          learner.sent["behavior/babble"][0].action)


def test_sim_node_lockstep_and_reset():
    node = FakeNode("world_sim")
    tick = sim_node.setup(node, WorldSimConfig())
    tick()  # everything alive: frame 0 goes out
    frames = node.sent["camera/frame"]
    assert [f.frame_seq for f in frames] == [0]
    cmd = msgs.WheelCommand(t=0, seq=0, frame_seq=0, action=0, omega_r=4.0, omega_l=4.0,
                            reason="action")
    node.feed("motor/wheels", cmd)
    node.feed("motor/wheels", cmd)  # stale: frame 0 was already answered
    assert [f.frame_seq for f in frames] == [0, 1]
    assert node.sent["sim/truth"][-1].pose[0] > 0
    reply = reset(node, env="empty", pose=[1, 2, 0])
    assert (reply.ok, reply.episode, reply.env, reply.error) == (True, 1, "empty", "")
    assert frames[-1].episode == 1
    assert node.sent["sim/truth"][-1].pose.tolist() == [1, 2, 0]
    bad = reset(node, env="mars")
    assert not bad.ok and "mars" in bad.error and bad.episode == 1
    for junk in (b"\xff", b'{"env": "empty"}', msgs.encode(cmd)):  # not a ResetRequest
        answer = msgs.decode(node.query("sim/reset", junk), msgs.ResetReply)
        assert not answer.ok and answer.error.startswith("bad reset request")


def test_sim_node_collision_event_and_obstacle_truth():
    node = FakeNode("world_sim")
    tick = sim_node.setup(node, WorldSimConfig(env="obstacles-fixed"))
    tick()
    truth = node.sent["sim/truth"][-1]
    assert truth.obstacles.shape == (4, 4) and truth.obstacle_boxes.shape == (4, 4)
    assert truth.obstacle_boxes[0, 2] > 0  # the first stands ahead, in view
    fwd = msgs.WheelCommand(t=0, seq=0, frame_seq=0, action=0, omega_r=4.0, omega_l=4.0,
                            reason="action")
    for k in range(200):
        node.feed("motor/wheels", dataclasses.replace(fwd, frame_seq=k))
    hits = [e for e in node.sent["sim/event"] if e.kind == "collision"]
    assert len(hits) == 1 and hits[0].detail == "obstacle 0"
    assert node.sent["sim/truth"][-1].collisions == 1
    reply = reset(node, env="youth", seed=4)
    assert reply.ok and node.sent["sim/truth"][-1].collisions == 0
    assert len(node.sent["sim/truth"][-1].obstacles) >= 2


def test_subsumption_is_not_poisoned_by_a_stray_frame_and_follows_a_restart():
    arb = Subsumption(("babble",))
    assert arb.propose("babble", 10, 3, True, 0.0).frame_seq == 10
    assert arb.propose("babble", 10, 4, True, 0.0) is None  # decided once
    assert arb.propose("babble", 10**6, 5, True, 0.0).frame_seq == 10**6  # a stray frame
    assert arb.propose("babble", 11, 6, True, 0.0).action == 6  # the loop goes on
    assert arb.propose("babble", 5, 1, True, 0.0) is None  # late: 11 was decided
    assert arb.propose("babble", 11, 7, True, 0.0) is None
    arb.reset()  # a new world_sim counts from 0 again
    assert arb.propose("babble", 11, 7, True, 0.0).action == 7


def request(env: str = "", seed: int = -1, pose=(), target=(), start=()) -> msgs.ResetRequest:
    return msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env=env, seed=seed,
                             pose=np.asarray(pose, float), target=np.asarray(target, float),
                             start=np.asarray(start, float))


def reset(node, **kw) -> msgs.ResetReply:
    return msgs.decode(node.query("sim/reset", msgs.encode(request(**kw))), msgs.ResetReply)


def test_bad_resets_change_nothing():
    node = FakeNode("world_sim")
    tick = sim_node.setup(node, WorldSimConfig(env="obstacles-fixed"))
    tick()
    events = len(node.sent["sim/event"])
    good = msgs.encode(request(env="youth"))
    for req in (msgs.encode(request(env="youth", seed=-3)),
                msgs.encode(request(pose=[0.55, 0.05, 0])),
                msgs.encode(request(pose=[1, 2])), msgs.encode(request(start=[0.5])),
                # off the floor: the world would stand still in float precision
                msgs.encode(request(pose=[1e308, 0, 0])), msgs.encode(request(pose=[0, 0, 1e9])),
                msgs.encode(request(env="target", target=[-2e3, 0])),
                msgs.encode(request(env="target", start=[1e300, 0.1])),
                good.replace(b"youth", b"yout\xff"), good[:-3]):
        reply = msgs.decode(node.query("sim/reset", req), msgs.ResetReply)
        assert not reply.ok and reply.error.startswith("bad reset request")
    assert len(node.sent["sim/event"]) == events  # no episode ended
    assert node.sent["camera/frame"][-1].episode == 0


def test_learner_starts_parse_and_refuse_clearly():
    from roboinfant.learner.settings import LearnerConfig, format_starts, parse_starts
    starts = [(100, 0.7213, 0.29), (101, 0.5, -0.4)]
    assert parse_starts(format_starts(starts)) == starts  # floats exactly
    for text, words in (("1,0.5", "not seed,distance,bearing"), ("x,0.5,0.1", "not seed"),
                        ("1,0.5,9", "out of range"), (";", "no episodes")):
        with pytest.raises(ValueError, match=words):
            LearnerConfig(mode="pursuit", starts=text).validate()
