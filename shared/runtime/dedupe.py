"""One copy of each message: a publisher's sequence numbers only go forward.

Peers that meet directly and through the router can hear one message twice, or a later one
before an earlier; the bus counts each publisher's ``source_sn`` (modulo 2**32) and drops what is
not newer than the last it handed on. Pure: no I/O.
"""

from __future__ import annotations


class SequenceCheck:
    """The last sequence number handed on, per publisher (session, entity)."""

    def __init__(self) -> None:
        self._last: dict[tuple[str, int], int] = {}

    def repeated(self, publisher: tuple[str, int], sn: int) -> int | None:
        """None for a message newer than its publisher's last (now the last); else that last
        number (the message is a second copy, or overtaken on another path)."""
        last = self._last.get(publisher)
        if last is not None and not 0 < (sn - last) % 2**32 < 2**31:
            return last
        self._last[publisher] = sn
        return None
