"""Messages that wait for their sender's liveliness token.

A service accepts a stream only from a session holding the liveliness token of the stream
table's publisher. Token and data travel apart, so a message may arrive before its sender's
token: it is parked until the token is heard (then handed on, in order), or rejected as foreign
after ``wait`` seconds. Pure: the caller gives the time, and what to do with a message that is
handed on or refused.
"""

from __future__ import annotations

from collections.abc import Callable

from roboinfant.messages import topics

MAX_SESSIONS = 16  # sessions whose messages may wait at once
MAX_WAITING = 256  # messages one session may have waiting


class Parking:
    """Per sender session, its messages waiting for its token: (arrival, stream, data)."""

    def __init__(self, hand_on: Callable[[str, bytes], None],
                 refuse: Callable[[str, str, str], None], wait: float = 1.0) -> None:
        self.hand_on, self.refuse, self.wait = hand_on, refuse, wait
        self._waiting: dict[str, list[tuple[float, str, bytes]]] = {}

    def __bool__(self) -> bool:
        return bool(self._waiting)

    def __contains__(self, zid: str) -> bool:
        return zid in self._waiting

    def park(self, zid: str, stream: str, data: bytes, now: float,
             speaks_for: Callable[[str, str], bool]) -> None:
        """Hold a message of ``zid`` until its token is heard (what waited too long goes
        first: on, if its token came meanwhile, else refused)."""
        self.expire(now, speaks_for)
        if len(self._waiting) >= MAX_SESSIONS and zid not in self._waiting:
            self.refuse(stream, topics.lookup(stream).publisher, zid)
            return
        waiting = self._waiting.setdefault(zid, [])
        if len(waiting) >= MAX_WAITING:
            _, st, _ = waiting.pop(0)
            self.refuse(st, topics.lookup(st).publisher, zid)
        waiting.append((now, stream, data))

    def waits(self, zid: str, service: str) -> bool:
        """True when a message of ``service`` from session ``zid`` is parked (what follows it
        waits too, so a stream keeps its order while its token is being heard)."""
        return any(topics.lookup(st).publisher == service for _, st, _ in
                   self._waiting.get(zid, ()))

    def expire(self, now: float, speaks_for: Callable[[str, str], bool]) -> None:
        """Hand on or refuse what has waited longer than ``wait`` s."""
        for z in list(self._waiting):
            waiting = self._waiting[z]
            while waiting and now - waiting[0][0] > self.wait:
                _, st, data = waiting.pop(0)
                by = topics.lookup(st).publisher
                if speaks_for(by, z):  # its token came while it waited
                    self.hand_on(st, data)
                else:
                    self.refuse(st, by, z)
            if not waiting:
                del self._waiting[z]

    def release(self, service: str, zid: str) -> None:
        """``zid``'s token of ``service`` was heard: hand on, in order, what it sent for that
        service's streams. One session can hold several services' tokens (a replay stands in
        for all it replays), heard one by one: what another of them sent waits for its own."""
        waiting = self._waiting.pop(zid, [])
        rest = []
        for item in waiting:
            if topics.lookup(item[1]).publisher == service:
                self.hand_on(item[1], item[2])
            else:
                rest.append(item)
        if rest:
            self._waiting[zid] = rest
