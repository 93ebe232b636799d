"""world_sim's node through the test double: lockstep, resets, collisions, bad resets."""

import dataclasses

import numpy as np

from roboinfant.messages import msgs
from roboinfant.runtime.testing import FakeNode
from roboinfant.world_sim import node as sim_node
from roboinfant.world_sim.settings import WorldSimConfig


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
