"""A fake node for testing services without a bus: it records declarations and replays inputs.

``FakeNode`` has the ``Node`` interface a service's ``setup`` uses, and shares none of its code
but the delivery: ``feed`` pushes a message (or raw bytes) through the same
decode-validate-handle path (``bus.deliver``), and whatever the service publishes lands in
``sent[stream]``.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections import Counter, defaultdict
from collections.abc import Callable, Sequence
from typing import Any

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus
from roboinfant.runtime.join import Join, subscribe_joined
from roboinfant.runtime.liveliness import AllAlive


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


class FakeNode:
    """A test double of ``bus.Node``, independent of it (as dora's MockNode is): scripted
    messages in through ``feed``, what the service publishes collected in ``sent``, the
    queries it asks in ``asked``. It decodes and counts as the node does (``bus.deliver``)."""

    def __init__(self, service: str, robot: str = topics.DEFAULT_ROBOT) -> None:
        self.service, self.robot = service, robot
        self.log = logging.getLogger(f"roboinfant.{service}")
        self.bad_log = bus.RateLimitedLog(self.log)
        self.received: Counter[str] = Counter()
        self.published: Counter[str] = Counter()
        self.rejected: Counter[str] = Counter()
        self.sim_time = 0.0
        self.stop_event = threading.Event()
        self.finished = False  # a source step's source ended (its work done)
        self.sent: dict[str, list[msgs.Message]] = defaultdict(list)
        self.queries: dict[str, Callable[[bytes], bytes]] = {}
        self.publishers: dict[str, FakePublisher] = {}
        self.asked: dict[str, list[bytes]] = defaultdict(list)
        self._handlers: dict[str, tuple[type[msgs.Message], Callable[[Any], None]]] = {}
        self._on_close: list[Callable[[], None]] = []
        self._lock = threading.RLock()
        self._asked = threading.Condition()

    def __enter__(self) -> FakeNode:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop, and run what the service asked to run at close."""
        self.stop_event.set()
        for fn in self._on_close:
            fn()
        self._on_close.clear()

    def on_close(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` at close."""
        self._on_close.append(fn)

    def publisher(self, stream: str) -> FakePublisher:
        """A recording publisher."""
        pub = FakePublisher(self, topics.lookup(stream))
        self.publishers[stream] = pub
        return pub

    def subscribe(self, stream: str, handler: Callable[[Any], None]) -> None:
        """Record the subscription."""
        self._handlers[stream] = (topics.lookup(stream).msg, handler)

    def join(self, streams: Sequence[str], handler: Callable[[dict[str, msgs.Message]], None],
             window: int = 64) -> Join:
        """As ``bus.Node.join``."""
        return subscribe_joined(self, streams, handler, window)

    def queryable(self, name: str, handler: Callable[[bytes], bytes]) -> None:
        """Record the queryable."""
        self.queries[name] = handler

    def request(self, name: str, payload: bytes, timeout: float = 5.0) -> list[bytes | None]:
        """Record the question; no one answers it."""
        with self._asked:
            self.asked[name].append(payload)
            self._asked.notify_all()
        return []

    def asker(self) -> Callable[[str, msgs.Message], None]:
        """A step's questions, recorded in ``asked`` at once (no one answers them)."""
        return lambda name, msg: self.request(name, msgs.encode(msg))

    def wait_asked(self, name: str, n: int, timeout: float = 10.0) -> list[bytes]:
        """The first ``n`` questions asked of ``name`` (from the service's worker threads), once
        they have been asked; AssertionError after ``timeout`` s."""
        with self._asked:
            if not self._asked.wait_for(lambda: len(self.asked[name]) >= n, timeout):
                raise AssertionError(f"{len(self.asked[name])} of {n} questions to {name}")
            return self.asked[name][:n]

    def locked(self, fn: Callable[[], None]) -> None:
        """Run ``fn()`` under the node's lock."""
        with self._lock:
            fn()

    def watch_liveliness(self) -> AllAlive:
        """Every service counts as alive."""
        return AllAlive()

    @property
    def subscriptions(self) -> set[str]:
        """Streams the service subscribed to."""
        return set(self._handlers)

    def feed(self, stream: str, msg: msgs.Message | bytes) -> None:
        """Deliver one message (or raw bytes) to the service's handler, as the node would."""
        data = msg if isinstance(msg, bytes) else msgs.encode(msg)
        cls, handler = self._handlers[stream]
        with self._lock:
            bus.deliver(self, stream, cls, handler, data)

    def query(self, name: str, payload: bytes) -> bytes:
        """Call a queryable's handler."""
        return self.queries[name](payload)
