"""The recording writer's chunk layout: camera frames apart, everything else together."""

import numpy as np
import pytest
from mcap.reader import make_reader

from roboinfant.messages import msgs
from roboinfant.recording import record


def test_a_flush_makes_a_frame_chunk_and_one_more_whatever_the_number_of_streams(tmp_path):
    path = tmp_path / "run.mcap"
    w = record.RecordingWriter(str(path))
    image = np.zeros((240, 320), np.uint8)
    n = 0
    for flush in range(3):
        for k in range(4):
            seq = 4 * flush + k
            w.write(record.stream_key("camera/frame"),
                    msgs.encode(msgs.Frame(t=seq / 30, seq=seq, frame_seq=seq, episode=0,
                                           image=image)), n)
            n += 1
            for stream in ("motor/wheels", "arbiter/action", "sim/event"):
                cls = {"motor/wheels": msgs.WheelCommand, "arbiter/action": msgs.Action,
                       "sim/event": msgs.SimEvent}[stream]
                w.write(record.stream_key(stream), _small(cls, seq), n)
                n += 1
        w.flush()
    w.close()
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        frame_id = next(c.id for c in summary.channels.values()
                        if c.topic.endswith("camera/frame"))
        chunks = summary.chunk_indexes
        assert len(chunks) == 6  # not one per stream per flush
        for ci in chunks:  # a chunk holds frames only, or no frame at all
            ids = set(ci.message_index_offsets)
            assert ids == {frame_id} or frame_id not in ids
        got = [(ch.topic, m.log_time) for _, ch, m in reader.iter_messages(log_time_order=False)]
    assert len(got) == n
    for stream in ("camera/frame", "motor/wheels", "sim/event"):  # each stream in order
        times = [t for topic, t in got if topic.endswith(stream)]
        assert times == sorted(times) and len(times) == 12


def _small(cls, seq: int) -> bytes:
    if cls is msgs.WheelCommand:
        m = msgs.WheelCommand(t=0.0, seq=seq, frame_seq=seq, action=0, omega_r=0.0,
                              omega_l=0.0, reason="action")
    elif cls is msgs.Action:
        m = msgs.Action(t=0.0, seq=seq, frame_seq=seq, action=0, source="babble")
    else:
        m = msgs.SimEvent(t=0.0, seq=seq, frame_seq=seq, kind="contact", episode=0,
                          detail="target")
    return msgs.encode(m)


@pytest.mark.parametrize("compression", sorted(record.COMPRESSIONS))
def test_every_compression_reads_back_and_a_cut_file_keeps_its_whole_chunks(tmp_path,
                                                                            compression):
    """zstd, lz4 and none: every reader goes through ``record.messages``; a file cut in its
    last chunk still gives every message of the chunks before (the salvage path)."""
    path = tmp_path / f"{compression}.mcap"
    w = record.RecordingWriter(str(path), compression=compression)
    rng = np.random.default_rng(0)
    sent = []
    for k in range(60):
        data = msgs.encode(msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                      image=rng.integers(0, 256, (24, 32), dtype=np.uint8)))
        w.write(record.stream_key("camera/frame"), data, k)
        sent.append(data)
        if k % 20 == 19:
            w.flush()
    w.close()
    with open(path, "rb") as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert {c.compression for c in chunks} == {"" if compression == "none" else compression}
    got = [m.data for _, m in record.messages(str(path), None, record.Recording(str(path)))]
    assert got == sent
    cut = tmp_path / f"{compression}.cut.mcap"
    cut.write_bytes(path.read_bytes()[:chunks[-1].chunk_start_offset + 40])  # in the last
    rec = record.Recording(str(cut))
    kept = [m.data for _, m in record.messages(str(cut), None, rec)]
    assert kept == sent[:40] and rec.problem


def test_an_unknown_compression_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="compression 'brotli': choose zstd, lz4, none"):
        record.RecordingWriter(str(tmp_path / "x.mcap"), compression="brotli")


def test_the_recorder_reads_a_message_s_header_and_nothing_of_bad_bytes():
    import msgpack
    frame = msgs.Frame(t=2.5, seq=7, frame_seq=7, episode=0,
                       image=np.zeros((240, 320), np.uint8))
    assert record.header_fields(msgs.encode(frame)) == ("Frame", 7, 2.5)
    assert record.header_fields(msgpack.packb({"_type": "X", "seq": "7", "t": "x"})) == (
        "X", -1, 0.0)
    assert record.header_fields(msgpack.packb({"_type": 3, "seq": 4, "t": 1})) == (None, 4, 1.0)
    for bad in (b"", b"\xc1", b"\x00\xff garbage", msgpack.packb([1, 2]),
                msgpack.packb({1: 2}), msgs.encode(frame)[:-5]):
        assert record.header_fields(bad) == (None, -1, 0.0), bad
