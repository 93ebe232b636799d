"""Babbling: actions held for their frames, seeded."""

from roboinfant.learner.babble import Babbler


def test_babbler_holds_and_is_seeded():
    a = [Babbler(hold=3, seed=1).next_action() for _ in range(1)]
    b1 = Babbler(hold=3, seed=1)
    seq = [b1.next_action() for _ in range(30)]
    assert seq[:3] == [seq[0]] * 3 and a[0] == seq[0]
    assert len(set(seq)) > 3
    b2 = Babbler(hold=3, seed=1)
    assert [b2.next_action() for _ in range(30)] == seq
