"""The learner's pursuit mode on the test double: an evaluation asks for its starts one by one,
a contact its frame carries ends the episode, a learner started mid-episode asks once."""

import logging

from roboinfant.learner import node as learner_node
from roboinfant.learner.settings import LearnerConfig
from roboinfant.runtime.testing import FakeNode
from roboinfant.science.actions import STOP_ACTION
from tests.unit.learner.observations import asked as _asked
from tests.unit.learner.observations import observation as _obs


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
