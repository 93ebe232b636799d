"""A behaviour acts the same whichever of an episode's operator event and the tracker's first
observation of it comes first (they come on different links: on a busy machine in either
order), so lockstep on the bus stays the run one process gives."""

from __future__ import annotations

import itertools

import numpy as np

from roboinfant import msgs
from roboinfant.actions import STOP_ACTION
from roboinfant.learner import node as learner_node
from roboinfant.learner import policy_file, pursuit
from roboinfant.learner.core import LearnerConfig
from roboinfant.learner.gate import EpisodeGate
from roboinfant.testing import FakeNode

H = dict(t=1.0, seq=0)


def test_gate_holds_an_episodes_inputs_until_its_event_and_keeps_their_order():
    g = EpisodeGate(wait=0.2)
    assert g.admit(-1, "untagged", 0.0)  # an older sender's: not held
    assert not g.admit(1, "a", 0.0) and not g.admit(1, "b", 0.01)
    assert not g.admit(-1, "behind", 0.02)  # behind held ones: order is kept
    assert g.expired(0.1) == []
    assert g.opened(1) == ["a", "b", "behind"]
    assert g.admit(1, "c", 0.3)  # its event was heard
    assert not g.admit(2, "d", 0.4)
    assert g.opened(1) == [] and g.expired(0.5) == []
    assert g.expired(0.61) == ["d"]  # episode 2's event never came: handled as it is
    assert g.admit(2, "e", 0.7)  # and the episode counts as heard


def _events(kind_first: str):
    """An operator event and five observations, the observation of the event's frame before
    or after it."""
    op = msgs.SimEvent(**H, frame_seq=10, kind="operator", episode=1, detail="",
                       box=np.array([100, 100, 20, 20], np.float32))
    obs = [("tracker/target", msgs.TargetObservation(
        t=1 + k / 30, seq=0, frame_seq=k, found=True, lost_side="none", x=60.0 + 3 * k,
        y=120.0, size=20.0 + k, size_level=0, score=0.1, episode=1)) for k in range(10, 16)]
    first = [("sim/event", op), obs[0]] if kind_first == "event" else [obs[0], ("sim/event", op)]
    return first + obs[1:]


def test_pursuit_acts_the_same_whichever_comes_first(tmp_path):
    q = np.random.default_rng(1).random((pursuit.N_STATES, pursuit.N_ACTIONS))
    path = str(tmp_path / "p.npz")
    policy_file.save_policy(path, q, pursuit.PursuitConfig(), pursuit.Curve())
    runs = {}
    for first in ("event", "observation"):
        node = FakeNode("learner")
        learner_node.setup(node, LearnerConfig(mode="pursuit", policy=path))
        for stream, m in _events(first):
            node.feed(stream, m)
        runs[first] = [(p.frame_seq, p.action) for p in node.sent["behavior/pursuit"]]
        node.close()
    assert runs["event"] == runs["observation"]
    assert [f for f, _ in runs["event"]] == list(range(10, 16))
    assert any(a != STOP_ACTION for _, a in runs["event"])  # the policy moves: not all stops


def test_youth_acts_the_same_whichever_comes_first(youth_policy_file):
    def feed_all(order):
        node = FakeNode("learner")
        learner_node.setup(node, LearnerConfig(mode="youth", policy=youth_policy_file))
        for stream, m in order:
            node.feed(stream, m)
        out = [(p.frame_seq, p.action, p.active) for p in node.sent["behavior/avoid"]]
        out += [(p.frame_seq, p.action) for p in node.sent["behavior/pursuit"]]
        node.close()
        return out
    op = ("sim/event", msgs.SimEvent(**H, frame_seq=0, kind="operator", episode=3, detail=""))
    target = ("tracker/target", msgs.TargetObservation(
        **H, frame_seq=0, found=True, lost_side="none", x=160.0, y=40.0, size=36.0,
        size_level=0, score=0.1, episode=3))
    big = ("tracker/obstacles", msgs.ObstacleCandidates(
        **H, frame_seq=0, boxes=np.array([[100, 0, 150, 120]], np.float32),
        scores=np.ones(1, np.float32), episode=3,
            memory=np.array([[1.5, 0.0, 0.2, 0.0]], np.float32)))
    runs = [feed_all(order) for order in itertools.permutations([op, target, big])]
    assert all(r == runs[0] for r in runs), runs
    assert runs[0][0][2]  # one decision with both halves: an obstacle in the way
