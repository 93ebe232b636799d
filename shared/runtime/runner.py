"""The generic runner round a step: what the step put in its outbox goes out on the node's
publishers, in order, and its notes into the node's log (complaints rate-limited by kind).
Every service's node uses it; the lab's local bus is another node it runs on."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox

Asker = Callable[[str, msgs.Message], None]


class Runner:
    """Publishers for a step's output streams, and the flush of its outbox onto them;
    ``asker(name, msg)`` asks its questions (without one, a step that asks is refused)."""

    def __init__(self, node: Any, outputs: Iterable[str], asker: Asker | None = None) -> None:
        self.node, self.asker = node, asker
        self.pubs = {stream: node.publisher(stream) for stream in outputs}

    def flush(self, box: Outbox) -> None:
        """Publish what ``box`` holds, ask its questions and log its notes; the box is left
        empty."""
        got = box.take()
        for stream, msg in got.messages:
            pub = self.pubs.get(stream)
            if pub is None:  # a step's own bug: said once in a while, the rest goes out
                self.node.bad_log.warning(
                    "undeclared:" + stream, f"the step put a message on {stream}, which is not "
                    f"one of its declared outputs ({', '.join(self.pubs) or 'none'}): dropped")
                continue
            pub.put(msg)
        for name, msg in got.asks:
            if self.asker is None:
                raise RuntimeError(f"the step asked {name}, and its runner has no asker")
            self.asker(name, msg)
        for note in got.notes:
            if note.kind:
                self.node.bad_log.warning(note.kind, note.text)
            elif note.level == "warning":
                self.node.log.warning("%s", note.text)
            else:
                self.node.log.info("%s", note.text)
