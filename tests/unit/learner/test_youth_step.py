"""Youth's step without a node: one joined frame gives a pursuit and an avoidance proposal;
a collision its frame carries is counted, and the room's contact asks for the next room."""

import numpy as np
import pytest

from roboinfant.learner.settings import LearnerConfig
from roboinfant.learner.youth_step import YouthStep
from roboinfant.messages import msgs
from tests.unit.learner.observations import observation as _obs


def _parts(k: int, **events) -> dict[str, msgs.Message]:
    none = np.zeros((0, 4), np.float32)
    return {"tracker/target": _obs(k, **events),
            "tracker/obstacles": msgs.ObstacleCandidates(
                t=k / 30, seq=k, frame_seq=k, boxes=none, scores=np.zeros(0, np.float32),
                **events)}


def test_a_rooms_collision_and_its_contact_are_both_counted(youth_policy_file):
    step = YouthStep(LearnerConfig(mode="youth", policy=youth_policy_file, seed=4))
    for k in range(4):
        step(_parts(k, episode=0, pointed=k == 0, collision=k == 1, contact=k == 3), k / 30)
    box = step.out.take()
    streams = [s for s, _ in box.messages]
    assert streams.count("behavior/pursuit") == 4 and streams.count("behavior/avoid") == 4
    ((name, req),) = box.asks
    assert name == "sim/reset" and req.seed == 5  # the next seed's room
    (done,) = step.agent.results
    assert done.contact and done.collisions == 1 and not done.success  # after one collision
    assert any("1 collisions" in n.text for n in box.notes)


def test_youth_without_a_policy_is_refused():
    with pytest.raises(ValueError, match="--policy"):
        YouthStep(LearnerConfig(mode="youth"))
