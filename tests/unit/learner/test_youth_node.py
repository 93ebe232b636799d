"""The learner's youth mode on the test double: a room ends at the contact its frame carries."""


import numpy as np

from roboinfant.learner import node as learner_node
from roboinfant.learner.settings import LearnerConfig
from roboinfant.messages import msgs
from roboinfant.runtime.testing import FakeNode
from tests.unit.learner.observations import asked as _asked
from tests.unit.learner.observations import observation as _obs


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
