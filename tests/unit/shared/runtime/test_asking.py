"""Asking sim/reset: a refusal is named (no reply, unreadable, its error) and said in one
line; the bus's asker asks in order from its worker thread, which the node's close joins."""

import logging
import threading

from roboinfant.messages import msgs
from roboinfant.runtime import asking
from roboinfant.runtime.testing import FakeNode


def _reply(ok: bool, error: str = "") -> bytes:
    return msgs.encode(msgs.ResetReply(t=0.0, seq=0, frame_seq=-1, ok=ok, episode=1, env="empty",
                                       error=error))


def test_a_refusal_is_named():
    assert asking.refusal(_reply(True)) == ""
    assert asking.refusal(_reply(False, "bad reset request: no env mars")) == \
        "bad reset request: no env mars"
    assert asking.refusal(None) == "no reply"
    assert asking.refusal(b"\x01junk").startswith("unreadable reply")


class Answering(FakeNode):
    """The test double, whose queryable answers: refused for seed 9, else ok."""

    def __init__(self) -> None:
        super().__init__("learner")
        self.done = threading.Event()

    def request(self, name, payload, timeout=5.0):
        super().request(name, payload, timeout)
        req = msgs.decode(payload, msgs.ResetRequest)
        if req.seed == 2:
            self.done.set()
        return [_reply(req.seed != 9, "no room 9")]


def test_the_threaded_asker_asks_in_order_and_warns_once_per_refusal(caplog):
    caplog.set_level(logging.WARNING)
    node = Answering()
    ask = asking.threaded(node)
    for seed in (9, 1, 2):
        ask("sim/reset", msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env="", seed=seed,
                                           pose=[], target=[], start=[], parents=""))
    assert node.done.wait(10.0)
    node.close()
    seeds = [msgs.decode(p, msgs.ResetRequest).seed for p in node.asked["sim/reset"]]
    assert seeds == [9, 1, 2]
    (line,) = [r.getMessage() for r in caplog.records]
    assert line.startswith("sim/reset refused (no room 9)")
