"""The runtime's one join: a frame's parts from several streams, matched by frame_seq."""

import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.runtime.join import Join
from roboinfant.runtime.testing import FakeNode


def _obs(k: int) -> msgs.TargetObservation:
    return msgs.TargetObservation(t=0.0, seq=k, frame_seq=k, found=False, lost_side="none",
                                  x=0.0, y=0.0, size=0.0, size_level=0, score=1.0)


def _cands(k: int) -> msgs.ObstacleCandidates:
    return msgs.ObstacleCandidates(t=0.0, seq=k, frame_seq=k, boxes=np.zeros((0, 4), np.float32),
                                   scores=np.zeros(0, np.float32))


def test_a_frame_completes_once_every_stream_has_it_in_whatever_order():
    j = Join(("a", "b"))
    assert j.add("a", _obs(0)) is None
    assert j.add("b", _obs(1)) is None  # another frame's part first
    parts = j.add("b", _obs(0))
    assert parts is not None and set(parts) == {"a", "b"} and parts["a"].frame_seq == 0
    assert j.pending() == 1
    assert j.add("a", _obs(1))["b"].frame_seq == 1
    assert j.pending() == 0


def test_frames_missing_a_part_are_dropped_after_the_window_and_a_restart_clears():
    j = Join(("a", "b"), window=4)
    for k in range(10):
        j.add("a", _obs(k))  # b never comes
    assert j.pending() == 5 and j.dropped == 5  # only the window is kept
    j.add("a", _obs(0))  # the publisher started again: far behind the newest
    assert j.pending() == 1 and j.dropped == 10
    assert j.add("b", _obs(0)) is not None


def test_a_join_needs_two_distinct_streams_and_knows_its_own():
    with pytest.raises(ValueError):
        Join(("a", "a"))
    with pytest.raises(ValueError):
        Join(("a",))
    with pytest.raises(KeyError, match="not joined"):
        Join(("a", "b")).add("c", _obs(0))


def test_node_join_hands_each_complete_frame_to_its_handler_once():
    node = FakeNode("learner")
    got: list[dict] = []
    node.join(("tracker/target", "tracker/obstacles"), got.append)
    node.feed("tracker/target", _obs(0))
    node.feed("tracker/target", _obs(1))
    assert got == []
    node.feed("tracker/obstacles", _cands(1))
    node.feed("tracker/obstacles", _cands(0))
    assert [p["tracker/target"].frame_seq for p in got] == [1, 0]
    assert all(isinstance(p["tracker/obstacles"], msgs.ObstacleCandidates) for p in got)
    node.close()
