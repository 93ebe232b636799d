"""The one join a service may need: messages of several streams matched by their frame.

Every message names the frame that caused it (``frame_seq``), and every reader's inputs for one
frame come from one publisher's streams (the tracker's observation and obstacles), so the join is
complete once each stream has delivered that frame's message. Frames whose other parts never come
(a publisher restarted, a message lost) are dropped once ``window`` newer frames have come.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from roboinfant.messages import msgs
from roboinfant.runtime.node_protocol import ServiceNode


class Join:
    """Messages of ``streams`` by frame_seq; ``add`` returns a frame's parts once complete."""

    def __init__(self, streams: Sequence[str], window: int = 64) -> None:
        if len(set(streams)) != len(streams) or len(streams) < 2:
            raise ValueError(f"a join needs two or more distinct streams, not {list(streams)}")
        self.streams = tuple(streams)
        self.window = window
        self.dropped = 0  # frames given up on: a part never came
        self._parts: dict[int, dict[str, msgs.Message]] = {}
        self._newest = -1

    def add(self, stream: str, msg: msgs.Message) -> dict[str, msgs.Message] | None:
        """Take one message; the frame's {stream: message} if it completed it, else None."""
        if stream not in self.streams:
            raise KeyError(f"{stream!r} is not joined here ({', '.join(self.streams)})")
        seq = msg.frame_seq
        if seq < self._newest - self.window:  # far behind: the publisher started again
            self.dropped += len(self._parts)
            self._parts.clear()
            self._newest = seq
        self._newest = max(self._newest, seq)
        parts = self._parts.setdefault(seq, {})
        parts[stream] = msg  # a repeat replaces (the bus drops true duplicates before this)
        if len(parts) == len(self.streams):
            return self._parts.pop(seq)
        for old in [k for k in self._parts if k < self._newest - self.window]:
            del self._parts[old]
            self.dropped += 1
        return None

    def pending(self) -> int:
        """Frames waiting for a part."""
        return len(self._parts)


def subscribe_joined(node: ServiceNode, streams: Sequence[str],
                     handler: Callable[[dict[str, msgs.Message]], None], window: int = 64) -> Join:
    """Subscribe ``node`` to each of ``streams`` and call ``handler`` with each complete frame's
    parts (``Node.join``; the test double joins through this too)."""
    j = Join(streams, window)

    def part(msg: msgs.Message, stream: str) -> None:
        parts = j.add(stream, msg)
        if parts is not None:
            handler(parts)

    for s in streams:
        node.subscribe(s, lambda msg, _s=s: part(msg, _s))
    return j
