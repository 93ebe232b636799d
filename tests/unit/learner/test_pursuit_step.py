"""Pursuit's step without a node: each observation gives one proposal; the episode a pointing
begins ends at its frame's contact with a reward, and the next episode is asked for in the
outbox (no thread, no bus)."""

from roboinfant.learner.pursuit_step import PursuitStep
from roboinfant.learner.settings import LearnerConfig
from tests.unit.learner.observations import observation as _obs


def test_a_pointed_episode_ends_at_its_contact_and_asks_for_the_next():
    step = PursuitStep(LearnerConfig(mode="pursuit", resets="learner", seed=3))
    for k in range(4):
        step({"tracker/target": _obs(k, 2, pointed=k == 0, contact=k == 3)}, now=k / 30)
    box = step.out.take()
    proposals = [m for s, m in box.messages if s == "behavior/pursuit"]
    states = [m for s, m in box.messages if s == "learner/state"]
    assert [p.frame_seq for p in proposals] == [0, 1, 2, 3]
    assert states and states[-1].reward == 1.0
    ((name, req),) = box.asks
    assert name == "sim/reset" and req.parents == "whole"
    assert any("episode 1: contact" in n.text for n in box.notes)


def test_without_learner_resets_the_world_starts_the_next_episode_itself():
    step = PursuitStep(LearnerConfig(mode="pursuit", resets="parents"))
    for k in range(3):
        step({"tracker/target": _obs(k, 0, pointed=k == 0, contact=k == 2)}, now=k / 30)
    assert step.out.take().asks == []
