"""A fake node for testing services without a bus: it records declarations and replays inputs.

``FakeNode`` has the ``Node`` interface a service's ``setup`` uses. ``feed`` pushes a message
(or raw bytes) through the same decode-validate-handle path as the real node, and whatever the
service publishes lands in ``sent[stream]``.
"""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from roboinfant import bus, msgs, topics


class FakePublisher:
    """Collects what a service publishes on one stream."""

    def __init__(self, node: FakeNode, stream: topics.Stream) -> None:
        self.node, self.stream, self.seq = node, stream, 0

    def put(self, msg: msgs.Message) -> msgs.Message:
        """Record the message, stamped and round-tripped through the wire format."""
        if not isinstance(msg, self.stream.msg):
            raise TypeError(f"{self.stream.name} carries {self.stream.msg.TYPE}, not {msg.TYPE}")
        msg = msgs.decode(msgs.encode(dataclasses.replace(msg, seq=self.seq)))
        self.seq += 1
        self.node.published[self.stream.name] += 1
        self.node.sent[self.stream.name].append(msg)
        return msg


class AllAlive:
    """A liveliness watcher for which every service is alive."""

    def missing(self, services: Any) -> set[str]:
        """Nothing is missing."""
        return set()

    def gone(self, services: Any) -> set[str]:
        """Nothing is gone."""
        return set()

    def on_return(self, service: str, fn: Any) -> None:
        """Nothing ever restarts here."""


class FakeNode(bus.Node):
    """A Node without zenoh: scripted inputs in, published messages collected."""

    def __init__(self, service: str, robot: str = topics.DEFAULT_ROBOT) -> None:
        super().__init__(service, bus.BusConfig(robot=robot))
        self.sent: dict[str, list[msgs.Message]] = defaultdict(list)
        self.queries: dict[str, Callable[[bytes], bytes]] = {}
        self.publishers: dict[str, FakePublisher] = {}

    def __enter__(self) -> FakeNode:
        return self

    def close(self) -> None:
        """Nothing to close."""
        self.stop_event.set()

    def publisher(self, stream: str) -> FakePublisher:  # type: ignore[override]
        """A recording publisher."""
        pub = FakePublisher(self, topics.lookup(stream))
        self.publishers[stream] = pub
        return pub

    def subscribe(self, stream: str, handler: Callable[[Any], None]) -> None:
        """Record the subscription."""
        self._handlers[stream] = (topics.lookup(stream).msg, handler)

    def queryable(self, name: str, handler: Callable[[bytes], bytes]) -> None:
        """Record the queryable."""
        self.queries[name] = handler

    def watch_liveliness(self) -> AllAlive:  # type: ignore[override]
        """Every service counts as alive."""
        return AllAlive()

    @property
    def subscriptions(self) -> set[str]:
        """Streams the service subscribed to."""
        return set(self._handlers)

    def feed(self, stream: str, msg: msgs.Message | bytes) -> None:
        """Deliver one message (or raw bytes) to the service's handler."""
        data = msg if isinstance(msg, bytes) else msgs.encode(msg)
        self._dispatch(stream, data)

    def query(self, name: str, payload: bytes) -> bytes:
        """Call a queryable's handler."""
        return self.queries[name](payload)
