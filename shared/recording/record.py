"""MCAP recordings: writing with small chunks, reading through the index or by a tolerant scan,
inspecting, recovering and comparing. No bus here; the recorder process lives in ``recorder``.

One channel per key expression, message encoding ``msgpack`` with the wire bytes verbatim, one
JSON Schema per message type, log time = receive time, publish time = the sender's sim time ``t``,
sequence = the sender's ``seq``. Run metadata goes into a ``roboinfant.run`` metadata record.
"""

from __future__ import annotations

import contextlib
import heapq
import json
import mmap
import os
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import msgspec
import zstandard
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from roboinfant.messages import msgs, topics
from roboinfant.recording import mcap_salvage as salvage
from roboinfant.recording import parts

PROFILE = "roboinfant"
CHUNK_BYTES = 4 << 20
# a recording's chunk compression (`record --compression`), as MCAP and rosbag2 offer them
COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
DEFAULT_COMPRESSION = "zstd"  # docs/recording.md: the sizes and write rates that chose it
MAGIC = salvage.MAGIC


class RecordingError(Exception):
    """A recording could not be read at all (the message says which file and what is wrong).
    A file that is MCAP but damaged is read past its damage instead: ``Recording.damage``."""


class NotMcap(RecordingError):
    """The file is not MCAP at all."""


class _Header(msgspec.Struct, rename={"type_": "_type"}):
    """The three fields a recorder reads of every message; the others skipped unread (a
    frame's image is not copied)."""

    type_: Any = None
    seq: Any = -1
    t: Any = 0.0


_HEADER = msgspec.msgpack.Decoder(_Header)


def header_fields(data: bytes) -> tuple[str | None, int, float]:
    """(type, seq, t) of wire bytes without validation; (None, -1, 0.0) if unreadable."""
    try:
        head = _HEADER.decode(data)
    except (msgspec.MsgspecError, ValueError):
        return None, -1, 0.0
    seq, t = head.seq, head.t
    return (head.type_ if isinstance(head.type_, str) else None,
            seq if isinstance(seq, int) else -1,
            float(t) if isinstance(t, (int, float)) else 0.0)


@dataclass
class SeqCheck:
    """Per-stream sequence bookkeeping: lost messages (gaps) and publisher restarts."""

    last: dict[str, int] = field(default_factory=dict)
    lost: dict[str, int] = field(default_factory=dict)
    restarts: dict[str, int] = field(default_factory=dict)

    def see(self, stream: str, seq: int) -> None:
        """Account one received sequence number."""
        prev = self.last.get(stream)
        if prev is not None and seq >= 0:
            if seq > prev + 1:
                self.lost[stream] = self.lost.get(stream, 0) + seq - prev - 1
            elif seq <= prev:
                self.restarts[stream] = self.restarts.get(stream, 0) + 1
        if seq >= 0:
            self.last[stream] = seq

    def forget(self) -> None:
        """Start every stream afresh: the gap a pause made is no loss (the streams stay
        known)."""
        self.last = dict.fromkeys(self.last)  # type: ignore[arg-type]


class RecordingWriter:
    """Writes bus messages to an MCAP file, buffered until ``flush``.

    On each flush the camera frames go into chunks of their own and everything else into one
    more, so a reader of the small streams (babyhood fit: flow, wheels, truth) never
    decompresses a frame through the index. A crash loses at most what came since the last
    flush.
    """

    def __init__(self, path: str, metadata: dict[str, str] | None = None,
                 compression: str = DEFAULT_COMPRESSION,
                 extra: dict[str, dict[str, str]] | None = None) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression {compression!r}: choose {', '.join(COMPRESSIONS)}")
        self.path = path
        self._fh = open(path, "wb")
        self._w = Writer(self._fh, chunk_size=CHUNK_BYTES,
                         compression=COMPRESSIONS[compression])
        self._w.start(profile=PROFILE, library="roboinfant")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.count = 0
        self.flushed = 0  # messages in the file as of the last flush that succeeded
        self.seqs = SeqCheck()
        # queued for the next flush, camera frames apart: [(time, channel, data, pub time, seq)]
        self._frames: list[tuple] = []
        self._rest: list[tuple] = []
        self._frame_channels: set[int] = set()
        if metadata:
            self._w.add_metadata("roboinfant.run", metadata)
        for name, values in (extra or {}).items():  # a part's place in its set, say
            self._w.add_metadata(name, values)
        self._w.flush()

    def size(self) -> int:
        """Bytes in the file so far (what the flushes wrote)."""
        return self._fh.tell()

    def _channel(self, key: str, type_name: str | None) -> int:
        cid = self._channels.get(key)
        if cid is not None:
            return cid
        schema_id = 0
        cls = msgs.MESSAGE_TYPES.get(type_name or "")
        if cls is not None:
            schema_id = self._schemas.get(cls.TYPE, 0)
            if not schema_id:
                schema_id = self._w.register_schema(
                    cls.TYPE, "jsonschema", json.dumps(msgs.json_schema(cls)).encode())
                self._schemas[cls.TYPE] = schema_id
        cid = self._w.register_channel(key, "msgpack", schema_id,
                                       {"type": type_name or "unknown"})
        self._channels[key] = cid
        if type_name == msgs.Frame.TYPE:
            self._frame_channels.add(cid)
        return cid

    def write(self, key: str, data: bytes, log_time_ns: int) -> None:
        """Queue one message's wire bytes (verbatim) for the next flush."""
        type_name, seq, t = header_fields(data)
        self.seqs.see(key, seq)
        cid = self._channel(key, type_name)
        queue = self._frames if cid in self._frame_channels else self._rest
        queue.append((log_time_ns, cid, data, max(0, int(t * 1e9)), max(0, seq)))
        self.count += 1

    def flush(self) -> None:
        """Write what is queued: the camera frames in chunks of their own, everything else
        together in time order. (A chunk per stream per flush made a ChunkIndex of about 600
        bytes every few messages, which the writer holds until ``close``: +8.8 % of the
        recorder's memory in a ten-minute soak.)"""
        for batch in (self._frames, self._rest):
            if not batch:
                continue
            batch.sort(key=lambda item: item[0])
            for log_time, cid, data, pub_time, seq in batch:
                self._w.add_message(cid, log_time=log_time, data=data, publish_time=pub_time,
                                    sequence=seq)
            batch.clear()
            self._w.flush()
        self.flushed = self.count

    def close(self, summary: dict[str, str] | None = None) -> None:
        """Write what is queued, the summary and the index, and close the file."""
        self.flush()
        if summary:
            self._w.add_metadata("roboinfant.summary", summary)
        self._w.finish()
        self._fh.close()

    def abandon(self) -> None:
        """Close the file as it is, after a write failed (a full disk): what the flushes before
        wrote stays, without an index (``recover`` makes it whole)."""
        try:
            self._fh.close()
        except OSError:
            pass


# -- reading ---------------------------------------------------------------------------------
@dataclass
class Recording:
    """What a file holds: channels, schemas, metadata, whether it was read through its index,
    and the places that could not be read (``damage``; reading went on past each)."""

    path: str
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    indexed: bool = False
    damage: list[salvage.Damage] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # a split set's lines (``parts``)
    parts: list[Recording] = field(default_factory=list)  # a split set's files, as read
    gaps: list[Gap] = field(default_factory=list)  # where it was paused (``info`` reads them)

    def damaged(self, offset: int, exc: BaseException) -> None:
        """Note that the record at ``offset`` could not be read, and why."""
        self.damage.append(salvage.Damage(offset, salvage.what(exc)))

    @property
    def problem(self) -> str | None:
        """One line naming the file and its damage (a split set: each part's, and the parts
        left out or missing), or None when it was read whole."""
        text = salvage.describe(self.damage)
        lines = ([f"{self.path}: {text}"] if text else []) + self.notes
        return "; ".join(lines) if lines else None


def _set_of(path: str) -> parts.Parts | None:
    """The split set ``path`` names (its directory or a part), None for a file of no set;
    RecordingError for a path that is neither."""
    if not os.path.exists(path):
        raise RecordingError(f"{path}: no such file or directory")
    try:
        return parts.parts_of(path)
    except ValueError as exc:
        raise RecordingError(str(exc)) from None


def is_set(path: str) -> bool:
    """Whether ``path`` names a split recording (its directory or its first part; a later
    part given alone is read as the file it is)."""
    if os.path.isdir(path):
        return True
    meta = parts.split_meta(path) if os.path.isfile(path) else None
    return meta is not None and meta.get("index") == "0"


def _check_magic(path: str) -> None:
    if not os.path.isfile(path):
        raise RecordingError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC))
    if head != MAGIC:
        raise NotMcap(f"{path}: not an MCAP file (bad magic)")


@contextlib.contextmanager
def _mapped(path: str) -> Iterator[mmap.mmap]:
    with open(path, "rb") as fh, mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
        yield buf


def files_of(path: str) -> list[str]:
    """The files a recording is read from: a split set's parts in order, or the file."""
    split = _set_of(path)
    return [path] if split is None else split.files


def has_index(path: str) -> bool:
    """Whether the file (a split set: every part) has a readable summary with chunk
    indexes."""
    if is_set(path):
        return all(_file_indexed(f) for f in files_of(path))
    return _file_indexed(path)


def _file_indexed(path: str) -> bool:
    summary = _summary(path)
    return summary is not None and bool(summary.chunk_indexes)


def _summary(path: str):
    """The file's summary if its CRC holds, else None (the callers then scan the file)."""
    try:
        with _mapped(path) as buf:
            if not salvage.summary_intact(buf):
                return None
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception:  # a damaged footer/summary: fall back to the scan
        return None
    return summary


def scan(path: str, streams: Iterable[str] | None = None,
         rec: Recording | None = None) -> Iterator[tuple[Channel, Message]]:
    """Every readable message in file order, without the index: a truncated tail, a corrupt
    chunk or a broken record is skipped (``rec.damage`` says where) and reading goes on at the
    next chunk whose CRC holds (``mcap_salvage.walk``). A split set: each part in turn."""
    rec = rec if rec is not None else Recording(path)
    split = _set_of(path)
    if split is not None:
        yield from parts.read(split, rec, _scan_file, Recording, streams=streams)
        return
    yield from _scan_file(path, streams, rec)


def _scan_file(path: str, streams: Iterable[str] | None, rec: Recording
               ) -> Iterator[tuple[Channel, Message]]:
    _check_magic(path)
    wanted = set(streams) if streams is not None else None
    summary = _summary(path)
    if summary is not None:  # every channel, also one whose chunk is damaged
        rec.channels.update(summary.channels)
        rec.schemas.update(summary.schemas)
    with _mapped(path) as buf:
        for pos, record in salvage.walk(buf, rec.damage):
            if isinstance(record, Message):
                ch = rec.channels.get(record.channel_id)
                if ch is not None and (wanted is None or ch.topic in wanted):
                    yield ch, record
            elif isinstance(record, (Channel, Schema)):
                known = rec.channels if isinstance(record, Channel) else rec.schemas
                if known.setdefault(record.id, record) != record:  # the first one holds
                    rec.damage.append(salvage.Damage(
                        pos, f"{type(record).__name__.lower()} {record.id} defined again "
                        "otherwise"))
            elif isinstance(record, Metadata):
                rec.metadata[record.name] = dict(record.metadata)


_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_MESSAGE_KEY = struct.Struct("<H4xQ8x")  # the same, read for its channel id and log time
_RECORD_HEAD = salvage.RECORD_HEAD
OP_MESSAGE = salvage.Opcode.MESSAGE


def indexed_payloads(path: str, streams: Iterable[str], rec: Recording
                     ) -> Iterator[tuple[str, int, bytes]] | None:
    """(key, log time, bytes) of some streams, file order, reading only the chunks the index
    says hold them and walking their records with ``struct`` (CRC-checked); a damaged chunk is
    skipped (``rec.damage``). The mcap reader does the same a field at a time in Python; this
    is the fast path of `babyhood fit`. None when the file has no usable index. A split set:
    each part in turn, through its index or by the scan."""
    split = _set_of(path)
    if split is not None:
        rec.indexed = True

        def part(f: str, streams: list[str], rec: Recording
                 ) -> Iterator[tuple[str, int, bytes]]:
            fast = _file_payloads(f, streams, rec)
            if fast is None:
                top.indexed = False
                fast = ((ch.topic, m.log_time, m.data) for ch, m in _scan_file(f, streams, rec))
            yield from fast
        top = rec
        return parts.read(split, rec, part, Recording, streams=list(streams))
    return _file_payloads(path, streams, rec)


def _file_payloads(path: str, streams: Iterable[str], rec: Recording
                   ) -> Iterator[tuple[str, int, bytes]] | None:
    summary = _summary(path)
    if summary is None or not summary.chunk_indexes:
        return None
    rec.indexed = True
    rec.channels.update(summary.channels)
    wanted = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in set(streams)}

    def walk() -> Iterator[tuple[str, int, bytes]]:
        dec = zstandard.ZstdDecompressor()
        # the loop of every record below: its names bound once
        record_head, message_head = _RECORD_HEAD.unpack_from, _MESSAGE_KEY.unpack_from
        hsize, msize = _RECORD_HEAD.size, _MESSAGE_HEAD.size
        with open(path, "rb") as fh:
            for ci in summary.chunk_indexes:
                if not wanted.keys() & ci.message_index_offsets.keys():
                    continue
                try:
                    fh.seek(ci.chunk_start_offset)  # a read is cheaper than a map's page faults
                    chunk, _end = salvage.chunk_from(fh.read(ci.chunk_length), 0)
                    data = salvage.chunk_data(chunk, dec)
                    found = []
                    add = found.append
                    off, end = 0, len(data)
                    while off < end:
                        op, length = record_head(data, off)
                        off += hsize
                        if off + length > end:
                            raise ValueError("a record runs past its chunk")
                        if op == OP_MESSAGE:
                            cid, log_time = message_head(data, off)
                            key = wanted.get(cid)
                            if key is not None:
                                add((key, log_time, data[off + msize:off + length]))
                        off += length
                except salvage.ERRORS as exc:
                    rec.damaged(ci.chunk_start_offset, exc)
                    continue
                yield from found

    return walk()


def messages(path: str, streams: Iterable[str] | None = None,
             rec: Recording | None = None, ordered: bool = True
             ) -> Iterator[tuple[Channel, Message]]:
    """Messages of some streams (key expressions) through the index when the file has one,
    else by the tolerant scan; in log-time order unless ``ordered`` is False (then in file
    order, cheaper). Ties in log time go in file order, as the mcap reader orders them. A
    damaged chunk is skipped and noted in ``rec.damage``; the others are all read. A split set
    (its directory or a part): each part in turn, in the set's order."""
    rec = rec if rec is not None else Recording(path)
    split = _set_of(path)
    if split is not None:
        yield from parts.read(split, rec, _file_messages, Recording, streams=streams,
                              ordered=ordered)
        return
    yield from _file_messages(path, streams, rec, ordered)


def _file_messages(path: str, streams: Iterable[str] | None, rec: Recording,
                   ordered: bool = True) -> Iterator[tuple[Channel, Message]]:
    _check_magic(path)
    summary = _summary(path)
    if summary is None or not summary.chunk_indexes:
        yield from _scan_file(path, streams, rec)
        return
    rec.indexed = True
    rec.channels.update(summary.channels)
    rec.schemas.update(summary.schemas)
    wanted = None if streams is None else set(streams)
    ids = {cid for cid, ch in summary.channels.items() if wanted is None or ch.topic in wanted}
    chunks = [ci for ci in summary.chunk_indexes
              if wanted is None or ids & ci.message_index_offsets.keys()]
    with _mapped(path) as buf:
        if ordered:
            yield from _in_log_time(buf, chunks, summary.channels, ids, rec)
        else:
            for ci in chunks:
                for _k, pair in _opened(buf, ci, summary.channels, ids, rec):
                    yield pair
        for mi in summary.metadata_indexes:
            try:
                meta = salvage.record_at(buf, mi.offset)
                if not isinstance(meta, Metadata):
                    raise ValueError("the index points at no metadata record")
            except salvage.ERRORS as exc:
                rec.damaged(mi.offset, exc)
                continue
            rec.metadata[meta.name] = dict(meta.metadata)


@dataclass
class ExportStats:
    """What an export read and wrote."""

    read: int = 0
    written: int = 0
    skipped: int = 0  # messages that did not decode (each named in ``problems``, first few)
    topics: list[str] = field(default_factory=list)
    problem: str | None = None  # the recording's damage, if any: what came before is written
    problems: list[str] = field(default_factory=list)


def run_metadata_of(path: str) -> dict:
    """The run a recording holds (its ``roboinfant.run`` metadata's ``run``: how `up` was
    called and every service's flags), {} when it says none (a file without an index, or
    from a bare `record`)."""
    rec = Recording(path)
    try:
        for _ in messages(path, (), rec):
            pass
        return json.loads(rec.metadata.get("roboinfant.run", {}).get("run", "{}")) or {}
    except (ValueError, RecordingError, OSError):
        return {}


def decoded(path: str, robot: str, stats: ExportStats,
            progress: Callable[[], None] | None = None) -> Iterator[tuple[str, msgs.Message,
                                                                           int]]:
    """(stream, message, log time) of every message of ``robot`` in the recording, for an
    export: ``stats`` counts what was read and names the first few that did not decode (they
    are skipped), and at the end the recording's damage; ``progress`` hears each message."""
    rec = Recording(path)
    for ch, m in messages(path, None, rec):
        if progress is not None:
            progress()
        stream = topics.stream_of(ch.topic, robot)
        if stream is None:
            continue
        stats.read += 1
        try:
            msg = msgs.decode(m.data)
        except msgs.MessageError as exc:
            stats.skipped += 1
            if len(stats.problems) < 5:
                stats.problems.append(f"{ch.topic} at {m.log_time} ns: {exc}")
            continue
        yield stream, msg, m.log_time
    stats.problem = rec.problem


def _opened(buf, ci, channels: dict[int, Channel], ids: set[int], rec: Recording
            ) -> list[tuple[int, tuple[Channel, Message]]]:
    """(index in its chunk, (channel, message)) of the wanted messages of one indexed chunk;
    none, and the damage noted, when the chunk cannot be read."""
    try:
        _chunk, records, _end = salvage.chunk_at(buf, ci.chunk_start_offset)
    except salvage.ERRORS as exc:
        rec.damaged(ci.chunk_start_offset, exc)
        return []
    return [(k, (channels[r.channel_id], r)) for k, r in enumerate(records)
            if isinstance(r, Message) and r.channel_id in ids]


def _in_log_time(buf, chunks: list, channels: dict[int, Channel], ids: set[int],
                 rec: Recording) -> Iterator[tuple[Channel, Message]]:
    """The chunks' messages merged by log time, opening each chunk when its start time comes
    up; ties go by chunk offset, then place in the chunk (the mcap reader's order)."""
    # (log time, chunk offset, index in its chunk or -1 for a chunk not yet opened, item)
    heap: list[tuple[int, int, int, object]] = [
        (ci.message_start_time, ci.chunk_start_offset, -1, ci) for ci in chunks]
    heapq.heapify(heap)
    while heap:
        _t, off, k, item = heapq.heappop(heap)
        if k >= 0:
            yield item
            continue
        for k, pair in _opened(buf, item, channels, ids, rec):
            heapq.heappush(heap, (pair[1].log_time, off, k, pair))


def stream_key(stream: str, robot: str = topics.DEFAULT_ROBOT) -> str:
    """A stream name or a full key expression -> the key expression."""
    return stream if stream.startswith(topics.ROOT + "/") else topics.key(stream, robot)


# -- info, recover, diff -----------------------------------------------------------------------
@dataclass
class StreamInfo:
    """Per-channel statistics of a recording."""

    key: str
    type: str
    count: int = 0
    first_ns: int = 0
    last_ns: int = 0
    seqs: SeqCheck = field(default_factory=SeqCheck)
    size: int = 0  # bytes of its messages (uncompressed)

    @property
    def rate(self) -> float:
        """Messages per second of receive time."""
        span = (self.last_ns - self.first_ns) / 1e9
        return (self.count - 1) / span if span > 0 and self.count > 1 else 0.0


@dataclass(frozen=True)
class Gap:
    """A pause of the recording: from its pause to its resume (log times, ns; the resume None
    when the recording ended paused) and the messages not written meanwhile."""

    paused_ns: int
    resumed_ns: int | None
    dropped: int = 0


def gaps_of(events: Iterable[tuple[int, msgs.RecorderEvent]]) -> list[Gap]:
    """The gaps of a recording's recorder/event messages, (log time, event) in order."""
    out: list[Gap] = []
    start: int | None = None
    for t, ev in events:
        if ev.kind == "pause" and start is None:
            start = t
        elif ev.kind == "resume" and start is not None:
            out.append(Gap(start, t, ev.dropped))
            start = None
    if start is not None:
        out.append(Gap(start, None))
    return out


def gaps(path: str, robot: str = topics.DEFAULT_ROBOT) -> list[Gap]:
    """Where the recording was paused (its recorder/event stream, read through the index)."""
    events = []
    for _ch, m in messages(path, [stream_key("recorder/event", robot)]):
        try:
            events.append((m.log_time, msgs.decode(m.data, msgs.RecorderEvent)))
        except msgs.MessageError:
            continue  # a damaged event: the gaps the others say
    return gaps_of(events)


def info(path: str) -> tuple[Recording, dict[str, StreamInfo]]:
    """Statistics of every stream of a file (a tolerant full scan); a pause's resume starts
    each stream's sequence afresh (the gap is no loss)."""
    rec = Recording(path)
    stats: dict[str, StreamInfo] = {}
    rec.gaps = gaps(path)  # the index's recorder/event, or a scan
    paused = [g.paused_ns for g in rec.gaps]
    for ch, m in scan(path, None, rec):
        s = stats.get(ch.topic)
        if s is not None and any(s.last_ns < t < m.log_time for t in paused):
            s.seqs.forget()  # a pause between this stream's last message and this one
        s = stats.get(ch.topic)
        if s is None:
            s = stats[ch.topic] = StreamInfo(ch.topic, ch.metadata.get("type", "?"),
                                             first_ns=m.log_time)
        s.count += 1
        s.size += len(m.data)
        s.first_ns = min(s.first_ns, m.log_time)
        s.last_ns = max(s.last_ns, m.log_time)
        s.seqs.see(ch.topic, m.sequence)
    return rec, stats


def recover(src: str, dst: str) -> tuple[int, str | None]:
    """Copy every readable message of ``src`` into a whole, indexed file ``dst``
    (RecordingError when the file is damaged and not one message is readable)."""
    rec = Recording(src)
    n = 0
    out: RecordingWriter | None = None
    tmp = dst + ".part"
    try:
        for ch, m in scan(src, None, rec):
            if out is None:
                out = RecordingWriter(tmp, rec.metadata.get("roboinfant.run"))
            out.write(ch.topic, m.data, m.log_time)
            n += 1
            if n % 2000 == 0:
                out.flush()
        if out is None:
            if rec.problem:  # a damaged file without one readable message: nothing to save
                raise RecordingError(f"{src}: no message is readable ({rec.problem}); "
                                     f"{dst} not written")
            out = RecordingWriter(tmp, rec.metadata.get("roboinfant.run"))
        out.close({"recovered_from": os.path.abspath(src), "messages": str(n),
                   "problem": rec.problem or "none"})
        os.replace(tmp, dst)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return n, rec.problem


def by_stream(path: str, streams: Iterable[str] | None) -> tuple[Recording, dict[str, list[bytes]]]:
    """Every message's bytes per stream, in file order."""
    rec = Recording(path)
    out: dict[str, list[bytes]] = {}
    for ch, m in messages(path, streams, rec):
        out.setdefault(ch.topic, []).append(bytes(m.data))
    return rec, out
