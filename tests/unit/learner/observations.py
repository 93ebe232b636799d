"""What the learner node tests feed the test double: observations carrying their frame's
events, and the sim/reset requests it asked."""

from roboinfant.messages import msgs
from roboinfant.runtime.testing import FakeNode


def observation(k: int, episode: int = 0, **events) -> msgs.TargetObservation:
    """Frame k's target observation (found, centred), with its frame's events."""
    return msgs.TargetObservation(t=k / 30, seq=k, frame_seq=k, found=True, lost_side="none",
                                  x=160.0, y=120.0, size=40.0, size_level=1, score=0.1,
                                  episode=episode, **events)


def asked(node: FakeNode, n: int) -> list[msgs.ResetRequest]:
    """The first ``n`` sim/reset requests the node asked (waiting for them)."""
    return [msgs.decode(p, msgs.ResetRequest) for p in node.wait_asked("sim/reset", n)]
