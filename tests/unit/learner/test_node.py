"""The learner service on the test double: episodes begin, end and are asked for from what each
observation carries (its frame's pointing and contact), with no other stream."""

import logging

import numpy as np

from roboinfant import msgs
from roboinfant.actions import STOP_ACTION
from roboinfant.learner import node as learner_node
from roboinfant.learner.settings import LearnerConfig
from roboinfant.testing import FakeNode


def _obs(k: int, episode: int = 0, **events) -> msgs.TargetObservation:
    return msgs.TargetObservation(t=k / 30, seq=k, frame_seq=k, found=True, lost_side="none",
                                  x=160.0, y=120.0, size=40.0, size_level=1, score=0.1,
                                  episode=episode, **events)


def _asked(node: FakeNode, n: int) -> list[msgs.ResetRequest]:
    return [msgs.decode(p, msgs.ResetRequest) for p in node.wait_asked("sim/reset", n)]


def test_pursuit_evaluation_asks_for_its_starts_and_counts_a_contact(caplog):
    node = FakeNode("learner")
    caplog.set_level(logging.WARNING)
    learner_node.setup(node, LearnerConfig(mode="pursuit", starts="5,0.6,0.1;6,0.8,-0.2"))
    assert node.subscriptions == {"tracker/target"}
    node.feed("tracker/target", _obs(0, 0, pointed=True))  # world_sim's own: not ours
    node.feed("tracker/target", _obs(1, 0))
    (first,) = _asked(node, 1)  # asked once, though episode 0 went on
    assert first.seed == 5 and first.start.tolist() == [0.6, 0.1]
    node.feed("tracker/target", _obs(2, 1, pointed=True))  # our first episode begins
    for k in range(3, 6):
        node.feed("tracker/target", _obs(k, 1))
    node.feed("tracker/target", _obs(6, 1, contact=True))
    second = _asked(node, 2)[1]
    assert second.seed == 6
    states = node.sent["learner/state"]
    assert states[-1].reward == 1.0  # the contact's reward ended it
    node.close()
    assert not [r for r in caplog.records if r.name.startswith("roboinfant")], \
        [r.getMessage() for r in caplog.records]  # the reset worker had nothing to complain of


def test_a_learner_started_mid_episode_asks_for_the_next_one_once():
    node = FakeNode("learner")
    learner_node.setup(node, LearnerConfig(mode="pursuit", resets="learner"))
    for k in range(40, 45):  # episode 3 began before this learner: its pointing was missed
        node.feed("tracker/target", _obs(k, 3))
    (req,) = _asked(node, 1)
    assert req.parents == "whole"
    assert [p.action for p in node.sent["behavior/pursuit"]] == [STOP_ACTION] * 5  # idle: stops
    node.feed("tracker/target", _obs(45, 4, pointed=True))
    node.feed("tracker/target", _obs(46, 4))
    assert len(node.asked["sim/reset"]) == 1
    node.close()


def test_youth_ends_its_room_at_the_contact_its_frame_carries(youth_policy_file):
    """The contact travels in the frame's observation: the room ends there (a success) and the
    next room is asked for; without the contact the room would run on."""
    node = FakeNode("learner")
    learner_node.setup(node, LearnerConfig(mode="youth", policy=youth_policy_file))
    none = np.zeros((0, 4), np.float32)
    for k in range(3):
        events = dict(episode=0, pointed=k == 0, contact=k == 2)
        node.feed("tracker/target", _obs(k, **events))
        node.feed("tracker/obstacles", msgs.ObstacleCandidates(
            t=k / 30, seq=k, frame_seq=k, boxes=none, scores=np.zeros(0, np.float32),
            **events))
    (req,) = _asked(node, 1)
    assert req.seed == 1  # the next room
    assert node.sent["learner/state"][-1].reward > 0
    node.close()
