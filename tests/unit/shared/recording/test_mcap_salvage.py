"""Reading a damaged recording goes on past the damage: every whole chunk is read, nothing is
made up, and each damaged place is named. Real files written by the recorder's writer."""

import os
import struct

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Message

from roboinfant.lab import offline
from roboinfant.messages import msgs
from roboinfant.recording import mcap_salvage, record

STREAMS = ("camera/frame", "tracker/flow", "motor/wheels")
FLUSHES = 8


def _write(path: str, flushes: int = FLUSHES) -> None:
    rng = np.random.default_rng(3)
    w = record.RecordingWriter(path, {"graph": "test"})
    n = 0
    for f in range(flushes):
        for k in range(6):
            seq = 6 * f + k
            head = dict(t=seq / 30, seq=seq, frame_seq=seq)
            w.write(record.stream_key("camera/frame"), msgs.encode(msgs.Frame(
                **head, episode=0, image=rng.integers(0, 256, (60, 80), dtype=np.uint8))), n)
            w.write(record.stream_key("tracker/flow"), msgs.encode(msgs.FlowField(
                **head, vectors=rng.normal(size=(7, 7, 2)).astype(np.float32),
                sad=np.zeros((7, 7), np.int32), valid=np.ones((7, 7), bool),
                centers=np.zeros((7, 7, 2), np.float32))), n + 1)
            w.write(record.stream_key("motor/wheels"), msgs.encode(msgs.WheelCommand(
                **head, action=seq % 25, omega_r=1.0, omega_l=2.0, reason="action")), n + 2)
            n += 3
        w.flush()
    w.close({"frames": str(6 * flushes)})


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("salvage") / "whole.mcap")
    _write(path)
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    return path, summary


def _key(ch, m):
    return ch.topic, m.log_time, m.sequence, bytes(m.data)


def _by_chunk(path, summary):
    """Each chunk's (offset, length) and the messages it holds."""
    with open(path, "rb") as fh:
        buf = fh.read()
    out = []
    for ci in summary.chunk_indexes:
        _c, records, _e = mcap_salvage.chunk_at(buf, ci.chunk_start_offset)
        out.append((ci.chunk_start_offset, ci.chunk_length,
                    {_key(summary.channels[r.channel_id], r) for r in records
                     if isinstance(r, Message)}))
    return out


def _damaged_copy(src, dst, edits):
    with open(src, "rb") as fh:
        data = bytearray(fh.read())
    for pos, value in edits:
        data[pos] = value
    with open(dst, "wb") as fh:
        fh.write(data)


def _cut_copy(src, dst, size):
    """The first ``size`` bytes of ``src`` as ``dst``."""
    with open(src, "rb") as fh:
        data = fh.read(size)
    with open(dst, "wb") as fh:
        fh.write(data)
    return dst


def _read_all(path):
    """Every message by the index and by the scan, with their Recordings."""
    out = {}
    for how in ("messages", "scan"):
        rec = record.Recording(path)
        got = [_key(ch, m) for ch, m in getattr(record, how)(path, None, rec)]
        out[how] = (got, rec)
    return out


def test_a_bad_chunk_in_the_middle_loses_only_itself(whole, tmp_path):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    in_order = {"messages": [_key(ch, m) for ch, m in record.messages(path)],
                "scan": [_key(ch, m) for ch, m in record.messages(path, ordered=False)]}
    everything = in_order["messages"]
    off, length, lost = chunks[len(chunks) // 2 + 1]  # flow and wheels (odd: not frames)
    assert any(k[0].endswith("tracker/flow") for k in lost)
    bad = str(tmp_path / "bad.mcap")
    with open(path, "rb") as fh:
        data = fh.read()
    _damaged_copy(path, bad, [(off + length - 20, data[off + length - 20] ^ 0xFF)])
    for how, (got, rec) in _read_all(bad).items():
        assert got == [k for k in in_order[how] if k not in lost], how
        assert [d.offset for d in rec.damage] == [off], how
        assert rec.problem.startswith(f"{bad}: damaged at byte {off} ("), how
    # the fast path of babyhood fit and recover read past it too
    rec = record.Recording(bad)
    fast = list(record.indexed_payloads(bad, [record.stream_key("tracker/flow")], rec))
    flows = [k for k in in_order["scan"] if k[0].endswith("tracker/flow") and k not in lost]
    assert fast == [(k[0], k[1], k[3]) for k in flows]
    assert [d.offset for d in rec.damage] == [off]
    n, problem = record.recover(bad, str(tmp_path / "r.mcap"))
    assert n == len(everything) - len(lost) and problem


def test_a_broken_length_resyncs_on_the_next_chunk_whose_crc_holds(whole, tmp_path):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    everything = [_key(ch, m) for ch, m in record.messages(path, ordered=False)]
    off, _length, lost = chunks[2]
    bad = str(tmp_path / "len.mcap")
    # the chunk's length now says 2^40 bytes: past the end of the file
    _damaged_copy(path, bad, [(off + 1 + 5, 0x01)])
    rec = record.Recording(bad)
    got = [_key(ch, m) for ch, m in record.scan(bad, None, rec)]
    assert got == [k for k in everything if k not in lost]
    assert [d.offset for d in rec.damage] == [off]
    assert "runs past the end of the file" in rec.problem


def test_several_bad_chunks_are_each_named_and_the_rest_read(whole, tmp_path):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    everything = [_key(ch, m) for ch, m in record.messages(path, ordered=False)]
    picked = chunks[1::3]
    with open(path, "rb") as fh:
        data = fh.read()
    edits = [(off + length // 2, data[off + length // 2] ^ 0x55) for off, length, _ in picked]
    bad = str(tmp_path / "several.mcap")
    _damaged_copy(path, bad, edits)
    lost = set().union(*(m for _o, _l, m in picked))
    for how, (got, rec) in _read_all(bad).items():
        assert sorted(got) == sorted(k for k in everything if k not in lost), how
        assert sorted(d.offset for d in rec.damage) == [off for off, _l, _m in picked], how
        assert f"and {len(picked) - 1} more damaged places" in rec.problem, how


def test_a_truncated_file_keeps_every_whole_chunk(whole, tmp_path):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    off, length, _ = chunks[5]
    cut = _cut_copy(path, str(tmp_path / "cut.mcap"), off + length // 3)
    rec = record.Recording(cut)
    got = {_key(ch, m) for ch, m in record.messages(cut, None, rec)}
    assert got == set().union(*(m for _o, _l, m in chunks[:5]))
    assert [d.offset for d in rec.damage] == [off] and not rec.indexed
    assert rec.metadata["roboinfant.run"] == {"graph": "test"}


def test_a_summary_whose_crc_fails_is_not_trusted(whole, tmp_path):
    path, summary = whole
    everything = sorted(_key(ch, m) for ch, m in record.messages(path))
    bad = str(tmp_path / "summary.mcap")
    with open(path, "rb") as fh:
        data = fh.read()
    # the first chunk index's chunk offset, in the summary: it would point at no chunk
    ci_at = data.index(struct.pack("<Q", summary.chunk_indexes[0].chunk_start_offset),
                       summary.chunk_indexes[-1].chunk_start_offset)
    _damaged_copy(path, bad, [(ci_at, data[ci_at] ^ 0x10)])
    assert not record.has_index(bad)
    rec = record.Recording(bad)
    assert sorted(_key(ch, m) for ch, m in record.messages(bad, None, rec)) == everything
    assert not rec.damage


def test_babyhood_fit_of_a_file_without_flow_says_so(tmp_path):
    path = str(tmp_path / "frames.mcap")
    w = record.RecordingWriter(path)
    w.write(record.stream_key("camera/frame"), msgs.encode(msgs.Frame(
        t=0.0, seq=0, frame_seq=0, episode=0, image=np.zeros((4, 4), np.uint8))), 0)
    w.close()
    with pytest.raises(ValueError, match="no infant/r0/tracker/flow"):
        offline.fit_file(path)


@pytest.mark.parametrize("seed", range(12))
def test_random_damage_never_raises_never_invents_and_keeps_untouched_chunks(whole, tmp_path,
                                                                            seed):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    everything = {_key(ch, m) for ch, m in record.messages(path)}
    rng = np.random.default_rng(seed)
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        data = fh.read()
    spots = rng.integers(8, size - 8, int(rng.integers(1, 30)))
    bad = str(tmp_path / f"random{seed}.mcap")
    _damaged_copy(path, bad, [(int(p), int(rng.integers(256)) ^ data[int(p)] or 1)
                              for p in spots])
    indexed = record.has_index(bad)  # the summary's CRC holds: every channel is known
    defined_in = chunks[:2]  # the writer defines each channel in the first chunk using it
    channels_ok = indexed or not any(off <= p < off + length for off, length, _ in defined_in
                                     for p in spots)
    for how, (got, rec) in _read_all(bad).items():
        assert set(got) <= everything, how  # nothing made up
        assert len(got) == len(set(got)), how  # nothing twice
        for off, length, held in chunks:
            if channels_ok and not any(off <= p < off + length for p in spots):
                assert held <= set(got), (how, off)  # a whole chunk is read
        if set(got) != everything:
            assert rec.problem, how


@pytest.mark.parametrize("opcode", [0x02, 0x04, 0x05, 0x06, 0x0C])
def test_a_damaged_opcode_between_chunks_stops_nothing_and_invents_nothing(whole, tmp_path,
                                                                          opcode):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    everything = [_key(ch, m) for ch, m in record.messages(path, ordered=False)]
    off, length, _ = chunks[3]
    with open(path, "rb") as fh:
        assert fh.read()[off + length] == 0x07  # the message index after the chunk
    bad = str(tmp_path / f"op{opcode}.mcap")
    _damaged_copy(path, bad, [(off + length, opcode)])
    rec = record.Recording(bad)
    assert [_key(ch, m) for ch, m in record.scan(bad, None, rec)] == everything
    assert len(rec.damage) <= 1 and all(d.offset == off + length for d in rec.damage)


def test_a_file_cut_between_records_is_named_as_unfinished(whole, tmp_path):
    path, summary = whole
    chunks = _by_chunk(path, summary)
    off, length, _ = chunks[4]
    # as a killed recorder leaves it: after a whole chunk
    cut = _cut_copy(path, str(tmp_path / "unfinished.mcap"), off + length)
    rec = record.Recording(cut)
    got = {_key(ch, m) for ch, m in record.scan(cut, None, rec)}
    assert got == set().union(*(m for _o, _l, m in chunks[:5]))
    assert "ends without a footer" in rec.problem


def test_recover_of_a_file_with_nothing_readable_writes_nothing(whole, tmp_path):
    """Every chunk damaged: recover says no message is readable, exits 1 through the CLI and
    leaves what was at the output path as it was."""
    from roboinfant import cli
    path, summary = whole
    with open(path, "rb") as fh:
        data = fh.read()
    flips = [(off + length - 20, data[off + length - 20] ^ 0xFF)
             for off, length, _ in _by_chunk(path, summary)]
    bad, out = str(tmp_path / "bad.mcap"), tmp_path / "out.mcap"
    _damaged_copy(path, bad, flips)
    out.write_bytes(b"kept")
    with pytest.raises(record.RecordingError, match="no message is readable .*not written$"):
        record.recover(bad, str(out))
    assert cli.main(["recover", bad, "-o", str(out)]) == 1
    assert out.read_bytes() == b"kept" and not os.path.exists(str(out) + ".part")
