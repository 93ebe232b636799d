"""MCAP recordings: writing with small chunks, reading through the index or by a tolerant scan,
inspecting, recovering and comparing. No bus here; the recorder process lives in ``recorder``.

One channel per key expression, message encoding ``msgpack`` with the wire bytes verbatim, one
JSON Schema per message type, log time = receive time, publish time = the sender's sim time ``t``,
sequence = the sender's ``seq``. Run metadata goes into a ``roboinfant.run`` metadata record.
"""

from __future__ import annotations

import json
import os
import struct
import zlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

import msgpack
import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from roboinfant import msgs, topics

PROFILE = "roboinfant"
CHUNK_BYTES = 4 << 20
MAGIC = b"\x89MCAP0\r\n"


class RecordingError(Exception):
    """A recording could not be read (the message says which file and what is wrong)."""


class NotMcap(RecordingError):
    """The file is not MCAP at all."""


class Damaged(RecordingError):
    """The file is MCAP but truncated or corrupt; ``saved`` messages were still readable."""

    def __init__(self, text: str, saved: int = 0) -> None:
        super().__init__(text)
        self.saved = saved


def header_fields(data: bytes) -> tuple[str | None, int, float]:
    """(type, seq, t) of wire bytes without validation; (None, -1, 0.0) if unreadable."""
    try:
        raw = msgpack.unpackb(data, raw=False)
        seq, t = raw.get("seq", -1), raw.get("t", 0.0)
        return (raw.get("_type"), seq if isinstance(seq, int) else -1,
                float(t) if isinstance(t, (int, float)) else 0.0)
    except Exception:
        return None, -1, 0.0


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


class RecordingWriter:
    """Writes bus messages to an MCAP file, buffered until ``flush``.

    On each flush the camera frames go into chunks of their own and everything else into one
    more, so a reader of the small streams (babyhood fit: flow, wheels, truth) never
    decompresses a frame through the index. A crash loses at most what came since the last
    flush.
    """

    def __init__(self, path: str, metadata: dict[str, str] | None = None) -> None:
        self.path = path
        self._fh = open(path, "wb")
        self._w = Writer(self._fh, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
        self._w.start(profile=PROFILE, library="roboinfant")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.count = 0
        self.seqs = SeqCheck()
        # queued for the next flush, camera frames apart: [(time, channel, data, pub time, seq)]
        self._frames: list[tuple] = []
        self._rest: list[tuple] = []
        self._frame_channels: set[int] = set()
        if metadata:
            self._w.add_metadata("roboinfant.run", metadata)
        self._w.flush()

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

    def close(self, summary: dict[str, str] | None = None) -> None:
        """Write what is queued, the summary and the index, and close the file."""
        self.flush()
        if summary:
            self._w.add_metadata("roboinfant.summary", summary)
        self._w.finish()
        self._fh.close()


# -- reading ---------------------------------------------------------------------------------
@dataclass
class Recording:
    """What a file holds: channels, schemas, metadata, and whether it was read whole."""

    path: str
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    indexed: bool = False
    problem: str | None = None


def _check_magic(path: str) -> None:
    if not os.path.isfile(path):
        raise RecordingError(f"{path}: no such file")
    with open(path, "rb") as fh:
        head = fh.read(len(MAGIC))
    if head != MAGIC:
        raise NotMcap(f"{path}: not an MCAP file (bad magic)")


def has_index(path: str) -> bool:
    """Whether the file has a readable summary with chunk indexes."""
    summary = _summary(path)
    return summary is not None and bool(summary.chunk_indexes)


def _summary(path: str):
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
    except Exception:  # a damaged footer/summary: fall back to the scan
        return None
    return summary


def scan(path: str, streams: Iterable[str] | None = None,
         rec: Recording | None = None) -> Iterator[tuple[Channel, Message]]:
    """Every complete message in file order, tolerating a truncated or corrupt tail.

    On damage, iteration ends and ``rec.problem`` says where (the messages before are kept).
    """
    _check_magic(path)
    rec = rec if rec is not None else Recording(path)
    wanted = set(streams) if streams is not None else None
    pos = 0
    with open(path, "rb") as fh:
        reader = StreamReader(fh, validate_crcs=True, record_size_limit=1 << 30)
        try:
            for record in reader.records:
                pos = fh.tell()
                if isinstance(record, Schema):
                    rec.schemas[record.id] = record
                elif isinstance(record, Channel):
                    rec.channels[record.id] = record
                elif isinstance(record, Metadata):
                    rec.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Message):
                    ch = rec.channels.get(record.channel_id)
                    if ch is None:
                        continue
                    if wanted is None or ch.topic in wanted:
                        yield ch, record
        except (McapError, EOFError, ValueError, KeyError, IndexError, OSError,
                UnicodeDecodeError, struct.error, zstandard.ZstdError) as exc:
            rec.problem = (f"{path}: damaged after byte {pos} "
                           f"({type(exc).__name__}: {str(exc)[:120] or 'truncated'})")


_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, crc
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_RECORD_HEAD = struct.Struct("<BQ")
OP_MESSAGE = 0x05


def indexed_payloads(path: str, streams: Iterable[str], rec: Recording
                     ) -> Iterator[tuple[str, int, bytes]] | None:
    """(key, log time, bytes) of some streams, file order, reading only the chunks the index
    says hold them and walking their records with ``struct`` (CRC-checked). The mcap reader
    does the same a field at a time in Python; this is the fast path of `babyhood fit`.
    None when the file has no usable index."""
    summary = _summary(path)
    if summary is None or not summary.chunk_indexes:
        return None
    rec.indexed = True
    rec.channels.update(summary.channels)
    wanted = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in set(streams)}

    def walk() -> Iterator[tuple[str, int, bytes]]:
        dec = zstandard.ZstdDecompressor()
        try:
            with open(path, "rb") as fh:
                for ci in summary.chunk_indexes:
                    if not wanted.keys() & ci.message_index_offsets.keys():
                        continue
                    fh.seek(ci.chunk_start_offset)
                    raw = fh.read(ci.chunk_length)
                    _op, _n, _s, _e, usize, crc = _CHUNK_HEAD.unpack_from(raw, 0)
                    pos = _CHUNK_HEAD.size
                    (clen,) = struct.unpack_from("<I", raw, pos)
                    comp = raw[pos + 4:pos + 4 + clen].decode()
                    pos += 4 + clen
                    (rlen,) = struct.unpack_from("<Q", raw, pos)
                    body = raw[pos + 8:pos + 8 + rlen]
                    if len(body) != rlen:
                        raise ValueError("chunk shorter than its length")
                    data = (dec.decompress(body, max_output_size=usize) if comp == "zstd"
                            else body if comp == "" else None)
                    if data is None:
                        raise ValueError(f"unsupported compression {comp!r}")
                    if crc and zlib.crc32(data) != crc:
                        raise ValueError("chunk CRC mismatch")
                    off, end = 0, len(data)
                    while off < end:
                        op, length = _RECORD_HEAD.unpack_from(data, off)
                        off += _RECORD_HEAD.size
                        if op == OP_MESSAGE:
                            cid, _seq, log_time, _pub = _MESSAGE_HEAD.unpack_from(data, off)
                            key = wanted.get(cid)
                            if key is not None:
                                yield key, log_time, data[off + _MESSAGE_HEAD.size:off + length]
                        off += length
        except (OSError, ValueError, struct.error, UnicodeDecodeError, zstandard.ZstdError) as exc:
            rec.problem = f"{path}: damaged ({type(exc).__name__}: {str(exc)[:120]})"

    return walk()


def messages(path: str, streams: Iterable[str] | None = None,
             rec: Recording | None = None, ordered: bool = True
             ) -> Iterator[tuple[Channel, Message]]:
    """Messages of some streams (key expressions) through the index when the file has one,
    else by a tolerant scan; in log-time order unless ``ordered`` is False (then in file order,
    cheaper). Damage sets ``rec.problem``."""
    _check_magic(path)
    rec = rec if rec is not None else Recording(path)
    summary = _summary(path)
    if summary is None or not summary.chunk_indexes:
        yield from scan(path, streams, rec)
        return
    rec.indexed = True
    rec.channels.update(summary.channels)
    rec.schemas.update(summary.schemas)
    topic_list = list(streams) if streams is not None else None
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh, validate_crcs=True)
            for _schema, ch, msg in reader.iter_messages(topics=topic_list,
                                                         log_time_order=ordered):
                yield ch, msg
            for m in reader.iter_metadata():
                rec.metadata[m.name] = dict(m.metadata)
    except (McapError, EOFError, ValueError, KeyError, IndexError, OSError,
            struct.error, zstandard.ZstdError) as exc:
        rec.problem = f"{path}: damaged ({type(exc).__name__}: {str(exc)[:120]})"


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

    @property
    def rate(self) -> float:
        """Messages per second of receive time."""
        span = (self.last_ns - self.first_ns) / 1e9
        return (self.count - 1) / span if span > 0 and self.count > 1 else 0.0


def info(path: str) -> tuple[Recording, dict[str, StreamInfo]]:
    """Statistics of every stream of a file (a tolerant full scan)."""
    rec = Recording(path)
    stats: dict[str, StreamInfo] = {}
    for ch, m in scan(path, None, rec):
        s = stats.get(ch.topic)
        if s is None:
            s = stats[ch.topic] = StreamInfo(ch.topic, ch.metadata.get("type", "?"),
                                             first_ns=m.log_time)
        s.count += 1
        s.first_ns = min(s.first_ns, m.log_time)
        s.last_ns = max(s.last_ns, m.log_time)
        s.seqs.see(ch.topic, m.sequence)
    return rec, stats


def recover(src: str, dst: str) -> tuple[int, str | None]:
    """Copy every readable message of ``src`` into a whole, indexed file ``dst``."""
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
