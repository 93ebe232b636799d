"""A step's outbox keeps its messages, questions and notes in order, and empties on take."""

from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Note, Outbox


def _event(k: int) -> msgs.SimEvent:
    return msgs.SimEvent(t=0.0, seq=0, frame_seq=k, kind="reset", episode=0, detail="")


def test_take_hands_over_everything_in_order_and_leaves_the_box_empty():
    box = Outbox()
    box.put("sim/event", _event(1))
    box.say("info", "one")
    box.put("sim/event", _event(2))
    box.ask("sim/reset", _event(3))
    box.say("warning", "two", kind="lockstep")
    got = box.take()
    assert [(s, m.frame_seq) for s, m in got.messages] == [("sim/event", 1), ("sim/event", 2)]
    assert [(n, m.frame_seq) for n, m in got.asks] == [("sim/reset", 3)]
    assert got.notes == [Note("info", "one"), Note("warning", "two", "lockstep")]
    again = box.take()
    assert (again.messages, again.asks, again.notes) == ([], [], [])
