"""The arbiter's subsumption: priority, one decision a frame, a stray frame, a restart."""

from roboinfant.arbiter.core import STOP_ACTION, Subsumption


def test_subsumption_priority():
    s = Subsumption(("avoid", "pursuit"))
    assert s.propose("pursuit", 0, 3, True, 0.0) is None  # waits for avoid
    d = s.propose("avoid", 0, 7, False, 0.0)
    assert (d.action, d.source) == (3, "pursuit")
    d = s.propose("avoid", 1, 9, True, 0.0)
    assert (d.action, d.source) == (9, "avoid")
    assert s.propose("pursuit", 1, 3, True, 0.0) is None  # already decided
    s.propose("avoid", 2, 1, False, 0.0)
    d = s.propose("pursuit", 2, 1, False, 0.0)
    assert (d.action, d.source) == (STOP_ACTION, "none")


def test_subsumption_is_not_poisoned_by_a_stray_frame_and_follows_a_restart():
    arb = Subsumption(("babble",))
    assert arb.propose("babble", 10, 3, True, 0.0).frame_seq == 10
    assert arb.propose("babble", 10, 4, True, 0.0) is None  # decided once
    assert arb.propose("babble", 10**6, 5, True, 0.0).frame_seq == 10**6  # a stray frame
    assert arb.propose("babble", 11, 6, True, 0.0).action == 6  # the loop goes on
    assert arb.propose("babble", 5, 1, True, 0.0) is None  # late: 11 was decided
    assert arb.propose("babble", 11, 7, True, 0.0) is None
    arb.reset()  # a new world_sim counts from 0 again
    assert arb.propose("babble", 11, 7, True, 0.0).action == 7
