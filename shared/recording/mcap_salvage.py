"""Reading MCAP past damage: every record that is whole, in file order, a bad chunk skipped.

The mcap library's readers stop at the first bad record, so one flipped byte in the middle of a
recording loses everything after it. Here a record that cannot be read (a chunk whose
decompression or CRC fails, a length past the end of the file, a record that does not parse) is
noted as damage and reading goes on at the next chunk whose CRC holds (``next_chunk``): a
damaged record's own length cannot be trusted, a chunk's CRC can. Pure functions over a buffer
(bytes or an mmap); no files opened here.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from io import BytesIO

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    Schema,
    Statistics,
)
from mcap.stream_reader import breakup_chunk

MAGIC = b"\x89MCAP0\r\n"
RECORD_HEAD = struct.Struct("<BQ")  # opcode, length of the body
CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
MAX_COMPRESSION_NAME = 64
FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offsets, summary crc

# Top-level records read whole; the rest (attachments, indexes, summary offsets) are skipped.
_READERS = {
    Opcode.HEADER: Header.read, Opcode.FOOTER: Footer.read, Opcode.SCHEMA: Schema.read,
    Opcode.CHANNEL: Channel.read, Opcode.METADATA: Metadata.read,
    Opcode.CHUNK_INDEX: ChunkIndex.read, Opcode.STATISTICS: Statistics.read,
    Opcode.DATA_END: DataEnd.read, Opcode.MESSAGE_INDEX: MessageIndex.read,
}
ERRORS = (McapError, EOFError, ValueError, KeyError, IndexError, OverflowError, MemoryError,
          UnicodeDecodeError, struct.error, zstandard.ZstdError)


@dataclass(frozen=True)
class Damage:
    """One unreadable place: the byte offset of the record and what was wrong with it."""

    offset: int
    what: str

    def __str__(self) -> str:
        return f"at byte {self.offset} ({self.what})"


def what(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {str(exc)[:120] or 'truncated'}"


def parse(op: int, body: bytes) -> McapRecord | None:
    """One top-level record from its body (after opcode and length), not a chunk
    (``chunk_from``); None for a kind not read here; raises on a body that does not parse or
    is shorter than its fields."""
    if op == Opcode.MESSAGE:
        return Message.read(ReadDataStream(BytesIO(body)), len(body))
    read = _READERS.get(op)
    if read is None:
        return None
    stream = ReadDataStream(BytesIO(body))
    rec = read(stream)
    if stream.count > len(body):
        raise ValueError("record longer than its length")
    return rec


def _span(buf, pos: int) -> tuple[int, int]:
    """(opcode, offset after the record) of the top-level record at ``pos``; EOFError when its
    length runs past the end of ``buf``."""
    op, length = RECORD_HEAD.unpack_from(buf, pos)
    end = pos + RECORD_HEAD.size + length
    if end > len(buf):
        raise EOFError(f"a record of {length} bytes runs past the end of the file")
    return op, end


def record_at(buf, pos: int) -> McapRecord | None:
    """The top-level record at ``pos`` (not a chunk); raises unless it is whole."""
    op, end = _span(buf, pos)
    return parse(op, bytes(buf[pos + RECORD_HEAD.size:end]))


def _chunk_fields(buf, pos: int) -> tuple[tuple[int, int, int, int], str, int, int, int]:
    """A chunk record's fixed fields (start, end time, uncompressed size, crc), its
    compression, where its records start, how long they are and the offset after the chunk;
    ValueError unless they fit its length and ``buf``."""
    op, end = _span(buf, pos)
    if op != Opcode.CHUNK or end - pos - RECORD_HEAD.size < CHUNK_HEAD.size + 8:
        raise ValueError("no whole chunk here")
    *fixed, clen = CHUNK_HEAD.unpack_from(buf, pos + RECORD_HEAD.size)
    at = pos + RECORD_HEAD.size + CHUNK_HEAD.size
    if clen > MAX_COMPRESSION_NAME or at + clen + 8 > end:
        raise ValueError("chunk shorter than its fields")
    comp = bytes(buf[at:at + clen]).decode()
    (dlen,) = struct.unpack_from("<Q", buf, at + clen)
    if at + clen + 8 + dlen > end:
        raise ValueError("chunk shorter than its records")
    return tuple(fixed), comp, at + clen + 8, dlen, end


def chunk_from(buf, pos: int) -> tuple[Chunk, int]:
    """The chunk record at ``pos`` (its data one copy out of ``buf``) and the offset after it;
    raises unless its fields fit its length and the file."""
    (start, stop, usize, crc), comp, data_at, dlen, end = _chunk_fields(buf, pos)
    return Chunk(compression=comp, data=bytes(buf[data_at:data_at + dlen]),
                 message_end_time=stop, message_start_time=start, uncompressed_crc=crc,
                 uncompressed_size=usize), end


def chunk_data(chunk: Chunk, dec: zstandard.ZstdDecompressor | None = None) -> bytes:
    """A chunk's records decompressed, CRC-checked; raises on damage."""
    if chunk.compression == "zstd":
        data = (dec or zstandard.ZstdDecompressor()).decompress(
            chunk.data, max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError("chunk's records are not its uncompressed size")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError("chunk CRC mismatch")
    return data


def chunk_records(chunk: Chunk) -> list[McapRecord]:
    """The records inside a chunk, decompressed and CRC-checked; raises on damage."""
    return breakup_chunk(Chunk(compression="", data=chunk_data(chunk),
                               message_end_time=chunk.message_end_time,
                               message_start_time=chunk.message_start_time,
                               uncompressed_crc=0, uncompressed_size=chunk.uncompressed_size))


def chunk_at(buf, pos: int) -> tuple[Chunk, list[McapRecord], int]:
    """The chunk record at ``pos``, its records and the offset after it; raises unless the
    record is a whole chunk that decompresses and whose CRC holds."""
    chunk, end = chunk_from(buf, pos)
    return chunk, chunk_records(chunk), end


def _plausible_chunk(buf, pos: int) -> bool:
    """Whether a chunk's fixed fields at ``pos`` fit the file and fill its length exactly
    (cheap; before decompressing). An uncompressed chunk must carry a CRC to be trusted."""
    try:
        (start, stop, _usize, crc), comp, data_at, dlen, end = _chunk_fields(buf, pos)
    except ERRORS:
        return False
    return start <= stop and data_at + dlen == end and (crc != 0 or comp != "")


def next_chunk(buf, pos: int, damage: list[Damage]) -> int | None:
    """The offset of the first whole chunk at or after ``pos`` whose CRC holds, or None; a
    chunk on the way whose fields fit but whose contents do not goes to ``damage``."""
    marker = bytes([Opcode.CHUNK])
    while True:
        pos = buf.find(marker, pos)
        if pos < 0:
            return None
        if _plausible_chunk(buf, pos):
            try:
                chunk_at(buf, pos)
                return pos
            except ERRORS as exc:
                damage.append(Damage(pos, what(exc)))
        pos += 1


def summary_intact(buf) -> bool:
    """Whether the file ends in a footer and magic and its summary section's CRC holds (the
    mcap reader reads a summary without checking it, and a bad chunk index loses a good
    chunk); True for a footer without a summary or without a CRC."""
    n = len(buf)
    at = n - len(MAGIC) - FOOTER.size
    if at < len(MAGIC) or bytes(buf[n - len(MAGIC):]) != MAGIC:
        return False
    op, length, start, _offsets, crc = FOOTER.unpack_from(buf, at)
    if op != Opcode.FOOTER or length != FOOTER.size - RECORD_HEAD.size or start > at:
        return False
    if start == 0 or crc == 0:
        return True
    return zlib.crc32(buf[start:n - len(MAGIC) - 4]) == crc


def walk(buf, damage: list[Damage]) -> Iterator[tuple[int, McapRecord]]:
    """(offset of its top-level record, record) of every readable record after the magic,
    chunks opened into their schemas, channels and messages; each unreadable place goes to
    ``damage`` and reading goes on at the next good chunk. Ends at the footer."""
    pos, n = len(MAGIC), len(buf)
    chunked = False  # a file that chunks its messages writes none outside chunks
    while pos < n:
        if pos + RECORD_HEAD.size > n:
            damage.append(Damage(pos, "truncated"))
            return
        try:
            op, end = _span(buf, pos)
            if op == Opcode.CHUNK:
                rec, end = chunk_from(buf, pos)
                inner, chunked = chunk_records(rec), True
            elif op == Opcode.MESSAGE and chunked:
                raise ValueError("a message record among chunks (a damaged opcode)")
            elif op == Opcode.FOOTER and end != n - len(MAGIC):
                raise ValueError("a footer before the end of the file (a damaged opcode)")
            else:
                rec, inner = record_at(buf, pos), None
        except ERRORS as exc:
            damage.append(Damage(pos, what(exc)))
            nxt = next_chunk(buf, pos + 1, damage)
            if nxt is None:
                return
            pos = nxt
            continue
        if inner is not None:
            for r in inner:
                yield pos, r
        elif rec is not None:
            yield pos, rec
            if isinstance(rec, Footer):
                return
        pos = end
    damage.append(Damage(n, "truncated: it ends without a footer"))


def describe(damage: list[Damage]) -> str | None:
    """One line for a list of damaged places: the first, and how many more."""
    if not damage:
        return None
    first = min(damage, key=lambda d: d.offset)
    more = f", and {len(damage) - 1} more damaged places" if len(damage) > 1 else ""
    return f"damaged {first}{more}"
