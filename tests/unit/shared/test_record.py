"""The recording writer's chunk layout: camera frames apart, everything else together."""

import numpy as np
from mcap.reader import make_reader

from roboinfant import msgs, record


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
