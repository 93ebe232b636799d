"""The black box (`record --snapshot S`): the last S seconds of every stream kept in memory, at
most a stated number of megabytes, and written as a file of their own on demand
(`call recorder/snapshot`) or on the world's event (`--snapshot-on collision`), together with
the seconds after it (`--snapshot-after`). Nothing else is written.

The same interface as ``RecordingWriter`` (the recorder's writer thread drives it): ``write``
takes each message into the ring, ``flush`` writes a snapshot whose seconds-after are over.
Each snapshot is a whole, indexed MCAP file with the run's metadata and a
``roboinfant.snapshot`` record (why it was written, the event's time, the window kept).
"""

from __future__ import annotations

import collections
import os
import time
from collections.abc import Callable

from roboinfant.messages import msgs
from roboinfant.recording.record import (
    DEFAULT_COMPRESSION,
    RecordingWriter,
    SeqCheck,
    header_fields,
)

SNAPSHOT = "roboinfant.snapshot"  # the metadata record of a snapshot file


def snapshot_name(output: str, k: int) -> str:
    """The path of snapshot ``k`` of ``-o NAME.mcap``: ``NAME.snapshot-000k.mcap`` beside it."""
    stem, ext = os.path.splitext(output)
    return f"{stem}.snapshot-{k:04d}{ext or '.mcap'}"


class BlackBox:
    """The ring of the last ``seconds`` (by receive time) of every message, at most
    ``max_bytes`` of payload (the oldest go first when either bound is passed; while a snapshot
    waits for its seconds after the event, what it needs from before the event is kept unless
    the byte bound needs the room). ``triggers``: the sim/event kinds that write a snapshot
    ``after`` seconds after them."""

    def __init__(self, output: str, seconds: float, max_bytes: int,
                 metadata: dict[str, str] | None = None, triggers: tuple[str, ...] = (),
                 after: float = 2.0, compression: str = DEFAULT_COMPRESSION,
                 event_key: str = "", clock: Callable[[], int] = time.time_ns,
                 said: Callable[[str, str], None] | None = None) -> None:
        self.output, self.seconds, self.max_bytes = output, seconds, max_bytes
        self.metadata, self.triggers, self.after = dict(metadata or {}), triggers, after
        self.compression, self.event_key, self.clock = compression, event_key, clock
        self.ring: collections.deque[tuple[str, bytes, int]] = collections.deque()
        self.bytes = self.peak = 0
        self.seqs = SeqCheck()
        self.count = self.flushed = 0
        self.files: list[str] = []
        self.pending: tuple[int, str] | None = None  # (event's receive time, why)
        self.path = output
        self.said = said  # (file, why) of each snapshot written: the recorder's log

    def write(self, key: str, data: bytes, log_time_ns: int) -> None:
        """Take one message into the ring (and note a triggering event)."""
        type_name, seq, _t = header_fields(data)
        self.seqs.see(key, seq)
        self.ring.append((key, data, log_time_ns))
        self.bytes += len(data)
        self.count += 1
        if (self.triggers and key == self.event_key and type_name == msgs.SimEvent.TYPE
                and self.pending is None):
            try:
                kind = msgs.decode(data, msgs.SimEvent).kind
            except msgs.MessageError:
                kind = ""
            if kind in self.triggers:
                self.pending = (log_time_ns, f"sim/event {kind}")
        self._evict(log_time_ns)
        self.peak = max(self.peak, self.bytes)  # held between messages: within the bound
        self._due(log_time_ns)

    def _evict(self, now_ns: int) -> None:
        keep_from = now_ns - int(self.seconds * 1e9)
        if self.pending is not None:  # what the waiting snapshot needs from before its event
            keep_from = min(keep_from, self.pending[0] - int(self.seconds * 1e9))
        while self.ring and (self.ring[0][2] < keep_from or self.bytes > self.max_bytes):
            _k, data, _t = self.ring.popleft()
            self.bytes -= len(data)

    def _due(self, now_ns: int) -> None:
        if self.pending is not None and now_ns >= self.pending[0] + int(self.after * 1e9):
            event, why = self.pending
            self.pending = None
            self.dump(why, event)

    def flush(self) -> None:
        """Write a snapshot whose seconds after its event are over (also while nothing comes)."""
        self.flushed = self.count
        self._due(self.clock())

    def snapshot(self) -> str:
        """Write what the ring holds now (`call recorder/snapshot`); the file's path."""
        return self.dump("asked", self.clock())

    def dump(self, why: str, event_ns: int) -> str:
        """Write the ring as a snapshot file of its own (whole and indexed); its path."""
        k = len(self.files)
        while os.path.exists(snapshot_name(self.output, k)):  # never over an earlier run's
            k += 1
        path = snapshot_name(self.output, k)
        first = self.ring[0][2] if self.ring else event_ns
        last = self.ring[-1][2] if self.ring else event_ns
        w = RecordingWriter(path, self.metadata, self.compression, extra={SNAPSHOT: {
            "why": why, "event_ns": str(event_ns), "first_ns": str(first),
            "last_ns": str(last), "seconds_before": f"{(event_ns - first) / 1e9:.3f}",
            "seconds_kept": f"{self.seconds:g}", "max_mb": f"{self.max_bytes / 1e6:g}"}})
        for key, data, t in self.ring:
            w.write(key, data, t)
        w.close({"messages": str(len(self.ring)), "why": why})
        self.files.append(path)
        if self.said is not None:
            self.said(path, why)
        return path

    def close(self, summary: dict[str, str] | None = None) -> None:
        """Write a snapshot still waiting for its seconds after (with what came)."""
        if self.pending is not None:
            event, why = self.pending
            self.pending = None
            self.dump(why + " (cut short: the recorder stopped)", event)

    def abandon(self) -> None:
        """Nothing is open between snapshots."""
