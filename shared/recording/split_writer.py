"""Writing one run as numbered files (`record --max-size MB`, `--max-duration S`): each part a
whole, indexed MCAP file of its own, started when the one before reached its size or its span.

``-o NAME.mcap`` becomes the directory ``NAME/`` of ``NAME_0000.mcap``, ``NAME_0001.mcap``, ...;
each part holds the run's metadata and ``roboinfant.split`` (the run's id, its place, the set's
name), and its summary says whether a part follows. The same interface as ``RecordingWriter``.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable

from roboinfant.recording import parts
from roboinfant.recording.record import DEFAULT_COMPRESSION, RecordingWriter, SeqCheck


def set_directory(output: str) -> tuple[str, str]:
    """(the directory a split run writes, the parts' stem) for ``-o NAME.mcap``."""
    stem = os.path.splitext(os.path.basename(output))[0] or "run"
    return os.path.join(os.path.dirname(os.path.abspath(output)), stem), stem


class SplitWriter:
    """Parts of at most ``max_bytes`` (0: no bound) and ``max_seconds`` of receive time (0: no
    bound), each checked after a flush, so a part ends on a flush boundary and may pass its
    size by the flush's chunk."""

    def __init__(self, folder: str, stem: str, metadata: dict[str, str] | None = None,
                 compression: str = DEFAULT_COMPRESSION, max_bytes: int = 0,
                 max_seconds: float = 0.0, clock: Callable[[], float] = time.monotonic) -> None:
        os.makedirs(folder, exist_ok=True)
        self.folder, self.stem, self.compression = folder, stem, compression
        self.max_bytes, self.max_seconds, self.clock = max_bytes, max_seconds, clock
        self.run_id = uuid.uuid4().hex
        self.metadata = dict(metadata or {})
        self.seqs = SeqCheck()  # across the parts: a gap is a gap wherever it falls
        self.files: list[str] = []
        self.count = self.flushed = 0
        self._part: RecordingWriter | None = None
        self._started, self._full = 0.0, False
        self._open()

    @property
    def path(self) -> str:
        """The part being written."""
        return self.files[-1]

    def _open(self) -> None:
        k = len(self.files)
        path = os.path.join(self.folder, parts.part_name(self.stem, k))
        part = RecordingWriter(path, self.metadata, self.compression, extra={
            parts.SPLIT: {"run_id": self.run_id, "index": str(k), "name": self.stem}})
        part.seqs = self.seqs
        self.files.append(path)
        self._part, self._started, self._full = part, self.clock(), False

    def write(self, key: str, data: bytes, log_time_ns: int) -> None:
        """Queue one message's wire bytes for the next flush (into the part being written; the
        first message after a full part closes it and opens the next, so no part is empty)."""
        assert self._part is not None
        if self._full:
            nxt = parts.part_name(self.stem, len(self.files))
            self._part.close({"messages_in_part": str(self._part.count), "next_part": nxt})
            self._open()
        self._part.write(key, data, log_time_ns)
        self.count += 1

    def flush(self) -> None:
        """Write what is queued; the part is full when it reached its size or its span."""
        assert self._part is not None
        self._part.flush()
        self.flushed = self.count
        self._full = bool(self._part.count and (
            (self.max_bytes and self._part.size() >= self.max_bytes)
            or (self.max_seconds and self.clock() - self._started >= self.max_seconds)))

    def close(self, summary: dict[str, str] | None = None) -> None:
        """Write what is queued and close the last part (its summary: ``summary`` and that it
        is the last)."""
        assert self._part is not None
        self._part.close({**(summary or {}), "messages_in_part": str(self._part.count),
                          "parts": str(len(self.files)), "last_part": "true"})

    def abandon(self) -> None:
        """Close the part being written as it is (a write failed): the parts before are whole."""
        if self._part is not None:
            self._part.abandon()
