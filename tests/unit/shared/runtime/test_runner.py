"""The runner publishes a step's messages on the node's publishers in order, hands its
questions to the asker, logs its notes (complaints through the rate-limited log), and refuses
a question it has no asker for."""

import logging

import pytest

from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.runner import Runner
from roboinfant.runtime.testing import FakeNode


def _event(k: int) -> msgs.SimEvent:
    return msgs.SimEvent(t=0.0, seq=0, frame_seq=k, kind="reset", episode=0, detail="")


def test_flush_publishes_asks_and_logs(caplog):
    caplog.set_level(logging.INFO)
    node = FakeNode("world_sim")
    asked = []
    runner = Runner(node, ("sim/event",), lambda name, msg: asked.append((name, msg.frame_seq)))
    box = Outbox()
    box.put("sim/event", _event(4))
    box.put("sim/event", _event(5))
    box.ask("sim/reset", _event(6))
    box.say("info", "all well")
    box.say("warning", "frame 5 was late", kind="lockstep")
    runner.flush(box)
    assert [(e.seq, e.frame_seq) for e in node.sent["sim/event"]] == [(0, 4), (1, 5)]
    assert asked == [("sim/reset", 6)]
    lines = [(r.levelname, r.getMessage()) for r in caplog.records]
    assert ("INFO", "all well") in lines
    assert any(level == "WARNING" and "frame 5 was late" in text for level, text in lines)
    runner.flush(box)  # empty now: nothing again
    assert len(node.sent["sim/event"]) == 2 and len(asked) == 1


def test_a_question_without_an_asker_is_refused():
    runner = Runner(FakeNode("tracker"), ())
    box = Outbox()
    box.ask("sim/reset", _event(0))
    with pytest.raises(RuntimeError, match="sim/reset"):
        runner.flush(box)


def test_a_message_on_an_undeclared_output_is_dropped_in_one_line_and_the_rest_go_out(caplog):
    node = FakeNode("world_sim")
    runner = Runner(node, ("sim/event",))
    box = Outbox()
    box.put("sim/truth", _event(1))  # not one of its outputs: a step's own bug
    box.put("sim/event", _event(2))
    runner.flush(box)
    assert [e.frame_seq for e in node.sent["sim/event"]] == [2] and not node.sent["sim/truth"]
    said = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert len(said) == 1 and "sim/truth, which is not one of its declared outputs" in said[0]
