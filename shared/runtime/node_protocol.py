"""The one node protocol: what a service's setup and the runtime may use of a node.

``bus.Node`` (the real bus), ``testing.FakeNode`` (the test double) and the local bus's
``LocalNode`` implement ``ServiceNode``; ``bus.deliver`` counts on any ``Counted`` node, and
``claim`` reads a real node's liveliness through ``watch_liveliness()``, never its insides.
Pure declarations: no I/O.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol, runtime_checkable

from roboinfant.messages import msgs


class BadLog(Protocol):
    """A rate-limited log of bad input (``bus.RateLimitedLog``)."""

    def warning(self, key: str, text: str) -> None:
        """Log ``text``, at most so often per ``key``."""


@runtime_checkable
class Counted(Protocol):
    """What ``bus.deliver`` counts on: messages received and rejected per stream, the latest
    sim time heard, and the log of bad input."""

    received: Counter[str]
    rejected: Counter[str]
    sim_time: float
    bad_log: BadLog


class LivenessWatch(Protocol):
    """Which services are alive (``liveliness.Liveliness`` on the bus, ``AllAlive`` off it)."""

    def missing(self, services: Iterable[str]) -> set[str]:
        """The services not alive now."""

    def gone(self, services: Iterable[str]) -> set[str]:
        """The services that were alive once and are not now."""

    def on_return(self, service: str, fn: Callable[[], None]) -> None:
        """Call ``fn`` when ``service`` comes back after it was gone."""

    def wait(self, services: Iterable[str], timeout: float,
             stop: threading.Event | None = None) -> set[str]:
        """Wait until every one of ``services`` is alive (or ``timeout`` s, or ``stop``); the
        ones still missing."""


class TokenWatch(LivenessWatch, Protocol):
    """A real bus's watcher: also every token key it holds, and every one it ever heard."""

    heard: set[str]

    def keys_of(self, service: str) -> list[str]:
        """The live token keys of ``service``."""


class PublisherLike(Protocol):
    """A typed publisher of one stream."""

    def put(self, msg: msgs.Message) -> Any:
        """Publish one message."""


@runtime_checkable
class ServiceNode(Counted, Protocol):
    """What a service's ``setup`` (and the runner under it) uses of its node."""

    service: str
    robot: str
    log: logging.Logger
    stop_event: threading.Event  # set: the node stops
    finished: bool  # it stopped because its work is done (a source that ended)

    def publisher(self, stream: str) -> PublisherLike:
        """A publisher of a stream of the table."""

    def subscribe(self, stream: str, handler: Callable[[Any], None]) -> None:
        """Hand each valid message of ``stream`` to ``handler``."""

    def join(self, streams: Sequence[str], handler: Callable[[dict[str, msgs.Message]], None],
             window: int = 64) -> Any:
        """Hand ``handler`` each frame's messages of ``streams`` once all have come."""

    def queryable(self, name: str, handler: Callable[[bytes], bytes]) -> None:
        """Answer the questions asked of ``name``."""

    def asker(self) -> Callable[[str, msgs.Message], None]:
        """How a step asks a queryable (answers come back as messages)."""

    def locked(self, fn: Callable[[], None]) -> None:
        """Run ``fn()`` as the handlers run."""

    def watch_liveliness(self) -> LivenessWatch:
        """The node's watcher of which services are alive."""

    def on_close(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` when the node closes."""

    def close(self) -> None:
        """Stop, run what was asked to run at close, and let go of the bus."""


class ClaimingNode(Protocol):
    """What ``claim`` reads of a real node: its service, robot, this instance's (host, pid),
    its session and its token watcher."""

    service: str
    robot: str
    where: tuple[str, int]
    session: Any

    def watch_liveliness(self) -> TokenWatch:
        """The node's liveliness watcher (the real bus's: token keys in it)."""
