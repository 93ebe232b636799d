"""Which services of a robot are alive on the bus: their liveliness tokens, as heard.

A token's key says the service, its host and pid, and its session; the watcher keeps the live
ones (with history, so those declared before it are heard too), which sessions hold each
service's tokens, and when one went, for ``speaks_for``'s grace.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import zenoh

from roboinfant.messages import topics


def token_where(key: str) -> tuple[str, int] | None:
    """(host, pid) from a liveliness token key ``…/alive/<service>/<host>/<pid>``."""
    parts = key.split("/")
    try:
        i = parts.index("alive")
        return parts[i + 2], int(parts[i + 3])
    except (ValueError, IndexError):
        return None


class Liveliness:
    """Tracks which services' liveliness tokens are alive (history included)."""

    def __init__(self, session: zenoh.Session, robot: str) -> None:
        self.alive: set[str] = set()
        self.seen: set[str] = set()  # ever alive
        self.heard: set[str] = set()  # every token key that came alive (the bus's history too)
        self.tokens: dict[str, set[str]] = {}  # service -> live token keys (host, pid in them)
        # service -> the sessions (last key part) holding its live tokens: replaced whole on a
        # token's change, so a callback thread reads it without the lock
        self._holders: dict[str, frozenset[str]] = {}
        self._gone: dict[str, float] = {}  # token key -> when it went (monotonic)
        self._returns: dict[str, list] = {}
        self._listeners: list = []
        self._cond = threading.Condition()
        self._prefix = topics.liveliness_key("", robot)
        self._sub = session.liveliness().declare_subscriber(self._prefix + "**", self._on,
                                                            history=True)

    def _on(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        name = key[len(self._prefix):].split("/")[0]
        back = False
        with self._cond:
            live = self.tokens.setdefault(name, set())
            if sample.kind == zenoh.SampleKind.PUT:
                back = name in self.seen and key not in live
                self._gone.pop(key, None)
                live.add(key)
                self.seen.add(name)
                self.heard.add(key)
            else:
                if key in live:
                    self._gone[key] = time.monotonic()
                live.discard(key)
            if live:
                self.alive.add(name)
            else:
                self.alive.discard(name)
            self._holders[name] = frozenset(k.rsplit("/", 1)[-1] for k in live)
            self._cond.notify_all()
            calls = list(self._returns.get(name, ())) if back else []
            heard = list(self._listeners) if sample.kind == zenoh.SampleKind.PUT else []
        for fn in calls:
            fn()
        for fn in heard:
            fn(name, key.rsplit("/", 1)[-1])

    def on_token(self, fn) -> None:
        """Call ``fn(service, last key part)`` for every token that comes alive."""
        with self._cond:
            self._listeners.append(fn)

    GONE_GRACE = 2.0  # s a departed token still vouches for what its session sent

    def speaks_for(self, service: str, zid: str) -> bool:
        """True when session ``zid`` holds a live token of ``service`` (the stream table's
        publisher of what it sent), or held one until less than GONE_GRACE s ago: a token's
        withdrawal travels ahead of the data its session sent just before closing. Never
        blocks: it runs on zenoh's callback threads."""
        if zid in self._holders.get(service, ()):  # the common case, first
            return True
        now, prefix, tail = time.monotonic(), f"{self._prefix}{service}/", "/" + zid
        with self._cond:
            for key, when in list(self._gone.items()):
                if now - when > self.GONE_GRACE:
                    del self._gone[key]
                elif key.startswith(prefix) and key.endswith(tail):
                    return True
        return False

    def keys_of(self, service: str) -> list[str]:
        """The live token keys of a service."""
        with self._cond:
            return list(self.tokens.get(service, ()))

    def on_return(self, service: str, fn) -> None:
        """Call ``fn()`` whenever ``service`` comes alive again after it was alive before (a
        restart: a new process, whatever its counters say)."""
        with self._cond:
            self._returns.setdefault(service, []).append(fn)

    def missing(self, services: list[str] | tuple[str, ...]) -> set[str]:
        """The services whose tokens are not alive now."""
        with self._cond:
            return set(services) - self.alive

    def gone(self, services: list[str] | tuple[str, ...]) -> set[str]:
        """The services that were alive once and are not now (a service never seen, e.g. one
        its graph lacks, is not gone)."""
        with self._cond:
            return (set(services) & self.seen) - self.alive

    def wait(self, services: list[str] | tuple[str, ...], timeout: float,
             stop: threading.Event | None = None) -> set[str]:
        """Wait until every service is alive; return the ones still missing at the timeout."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while not set(services) <= self.alive:
                left = deadline - time.monotonic()
                if left <= 0 or (stop is not None and stop.is_set()):
                    break
                self._cond.wait(timeout=min(left, 0.1))
            return set(services) - self.alive

    def close(self) -> None:
        """Undeclare the subscriber."""
        self._sub.undeclare()


class AllAlive:
    """A liveliness watcher for which every service is alive and none restarts (the test double's
    and the lab's local bus)."""

    def missing(self, services: Any) -> set[str]:
        """Nothing is missing."""
        return set()

    def gone(self, services: Any) -> set[str]:
        """Nothing is gone."""
        return set()

    def on_return(self, service: str, fn: Any) -> None:
        """Nothing ever restarts here."""

    def wait(self, services: Any, timeout: float, stop: Any = None) -> set[str]:
        """Everyone is alive already."""
        return set()
