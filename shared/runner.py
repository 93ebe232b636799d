"""The generic runner round a step: what the step put in its outbox goes out on the node's
publishers, in order, and its notes into the node's log (complaints rate-limited by kind).
Every service's node uses it; the lab's local bus is another node it runs on."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from roboinfant.outbox import Outbox


class Runner:
    """Publishers for a step's output streams, and the flush of its outbox onto them."""

    def __init__(self, node: Any, outputs: Iterable[str]) -> None:
        self.node = node
        self.pubs = {stream: node.publisher(stream) for stream in outputs}

    def flush(self, box: Outbox) -> None:
        """Publish what ``box`` holds and log its notes; the box is left empty."""
        messages, notes = box.take()
        for stream, msg in messages:
            self.pubs[stream].put(msg)
        for note in notes:
            if note.kind:
                self.node.bad_log.warning(note.kind, note.text)
            elif note.level == "warning":
                self.node.log.warning("%s", note.text)
            else:
                self.node.log.info("%s", note.text)
