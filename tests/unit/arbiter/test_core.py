"""The arbiter's subsumption (§5) as a step on the runtime's join: priority, a higher behaviour
that has not proposed blocks the frame, stop when none is active, one decision a frame, and a
restarted world_sim's frames from 0 again."""

import numpy as np

from roboinfant.arbiter.core import STOP_ACTION, ArbiterConfig, subsume
from roboinfant.arbiter.step import ArbiterStep
from roboinfant.messages import msgs
from roboinfant.runtime.step import run_step
from roboinfant.runtime.testing import FakeNode


def prop(behavior: str, k: int, action: int, active: bool) -> msgs.BehaviorProposal:
    return msgs.BehaviorProposal(t=k / 30, seq=k, frame_seq=k, behavior=behavior, action=action,
                                 values=np.zeros(25, np.float32), active=active)


def test_subsume_takes_the_first_active_behaviour_in_priority_or_stops():
    pri = ("avoid", "pursuit")
    assert subsume(pri, {"avoid": (7, False), "pursuit": (3, True)}) == (3, "pursuit")
    assert subsume(pri, {"avoid": (9, True), "pursuit": (3, True)}) == (9, "avoid")
    assert subsume(pri, {"avoid": (1, False), "pursuit": (1, False)}) == (STOP_ACTION, "none")


def test_the_arbiter_step_decides_each_frame_once_all_have_proposed():
    node = FakeNode("arbiter")
    run_step(node, ArbiterStep(ArbiterConfig(priority=("avoid", "pursuit"))))
    assert node.subscriptions == {"behavior/avoid", "behavior/pursuit"}
    node.feed("behavior/pursuit", prop("pursuit", 0, 3, True))
    assert not node.sent["arbiter/action"]  # avoid has not proposed: it may want control
    node.feed("behavior/avoid", prop("avoid", 0, 7, False))
    node.feed("behavior/avoid", prop("avoid", 1, 9, True))
    node.feed("behavior/pursuit", prop("pursuit", 1, 3, True))
    node.feed("behavior/avoid", prop("avoid", 2, 1, False))
    node.feed("behavior/pursuit", prop("pursuit", 2, 1, False))
    got = [(a.frame_seq, a.action, a.source) for a in node.sent["arbiter/action"]]
    assert got == [(0, 3, "pursuit"), (1, 9, "avoid"), (2, STOP_ACTION, "none")]


def test_a_restarted_world_sims_frames_from_zero_are_decided_again():
    node = FakeNode("arbiter")
    run_step(node, ArbiterStep(ArbiterConfig(priority=("avoid", "pursuit"))))
    for k in range(5000, 5100):
        node.feed("behavior/avoid", prop("avoid", k, 1, False))
        node.feed("behavior/pursuit", prop("pursuit", k, 2, True))
    node.feed("behavior/pursuit", prop("pursuit", 5100, 2, True))  # its avoid never came
    for k in range(3):  # world_sim restarted: frames count from 0 again
        node.feed("behavior/pursuit", prop("pursuit", k, 4, True))
        node.feed("behavior/avoid", prop("avoid", k, 1, False))
    tail = [(a.frame_seq, a.action) for a in node.sent["arbiter/action"][-3:]]
    assert tail == [(0, 4), (1, 4), (2, 4)] and len(node.sent["arbiter/action"]) == 103


def test_one_behaviour_is_one_stream_each_proposal_a_decision():
    node = FakeNode("arbiter")
    run_step(node, ArbiterStep(ArbiterConfig()))
    assert node.subscriptions == {"behavior/babble"}
    for k, a in enumerate([5, 6, 7]):
        node.feed("behavior/babble", prop("babble", k, a, True))
    assert [a.action for a in node.sent["arbiter/action"]] == [5, 6, 7]
