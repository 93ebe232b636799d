"""The black box: the last S seconds in memory, never more than its megabytes; a snapshot on
demand or on the world's event with the seconds after it, each a whole indexed file holding the
S seconds before frame for frame."""

import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.recording import record
from roboinfant.recording.black_box import SNAPSHOT, BlackBox

FRAMES = record.stream_key("camera/frame")
EVENTS = record.stream_key("sim/event")
S = 1_000_000_000  # ns a second
FPS = 30


def _frame(k: int) -> bytes:
    return msgs.encode(msgs.Frame(t=k / FPS, seq=k, frame_seq=k, episode=0,
                                  image=np.full((24, 32), k % 256, np.uint8)), seq=k)


def _event(k: int, kind: str) -> bytes:
    return msgs.encode(msgs.SimEvent(t=k / FPS, seq=0, frame_seq=k, kind=kind, episode=0,
                                     detail="obstacle 1"), seq=k)


def _feed(box: BlackBox, frames: int, events: dict[int, str] | None = None) -> None:
    for k in range(frames):
        t = 10 * S + k * S // FPS
        box.write(FRAMES, _frame(k), t)
        if events and k in events:
            box.write(EVENTS, _event(k, events[k]), t)


def _frames_of(path: str) -> list[int]:
    return [msgs.decode(m.data).frame_seq for _, m in record.messages(path, [FRAMES])]


def test_an_event_writes_the_seconds_before_it_frame_for_frame_and_the_seconds_after(tmp_path):
    out = str(tmp_path / "box.mcap")
    box = BlackBox(out, seconds=2.0, max_bytes=50_000_000, metadata={"graph": "youth"},
                   triggers=("collision",), after=1.0, event_key=EVENTS)
    _feed(box, 300, {200: "contact", 240: "collision"})  # a contact is not asked for
    assert len(box.files) == 1 and box.files[0] == str(tmp_path / "box.snapshot-0000.mcap")
    got = _frames_of(box.files[0])
    # two seconds before the collision at frame 240, and the one after it, each frame once
    assert got == list(range(240 - 2 * FPS, 240 + FPS + 1))
    assert record.has_index(box.files[0])
    rec = record.Recording(box.files[0])
    kinds = [msgs.decode(m.data).kind for _, m in record.messages(box.files[0], [EVENTS], rec)]
    assert kinds == ["contact", "collision"]
    meta = rec.metadata[SNAPSHOT]
    assert meta["why"] == "sim/event collision" and float(meta["seconds_before"]) == 2.0
    assert rec.metadata["roboinfant.run"]["graph"] == "youth"


def test_the_ring_never_holds_more_than_its_seconds_or_its_megabytes(tmp_path):
    size = len(_frame(599))
    box = BlackBox(str(tmp_path / "b.mcap"), seconds=10.0, max_bytes=40 * size)
    _feed(box, 600)  # 20 s at 30 frames a second: the megabytes bind first
    assert box.peak <= 40 * size and box.bytes == sum(len(d) for _, d, _ in box.ring)
    path = box.snapshot()
    assert _frames_of(path) == list(range(600 - len(box.ring), 600)) and len(box.ring) >= 39
    timed = BlackBox(str(tmp_path / "t.mcap"), seconds=1.0, max_bytes=10**9)
    _feed(timed, 600)  # the seconds bind first
    assert _frames_of(timed.snapshot()) == list(range(600 - FPS - 1, 600))
    assert timed.files == [str(tmp_path / "t.snapshot-0000.mcap")]
    assert timed.snapshot().endswith("t.snapshot-0001.mcap")  # each its own file


def test_an_event_near_the_end_is_written_at_close_and_a_bad_event_is_no_trigger(tmp_path):
    box = BlackBox(str(tmp_path / "c.mcap"), seconds=1.0, max_bytes=10**9,
                   triggers=("collision",), after=5.0, event_key=EVENTS)
    box.write(EVENTS, b"\x00junk", 9 * S)  # not a SimEvent: ignored
    _feed(box, 90, {80: "collision"})
    assert box.files == []  # its five seconds after have not come
    box.close()
    (path,) = box.files
    assert _frames_of(path) == list(range(80 - FPS, 90))
    assert _why(path) == "sim/event collision (cut short: the recorder stopped)"


def _why(path: str) -> str:
    rec = record.Recording(path)
    for _ in record.messages(path, [FRAMES], rec):
        pass
    return rec.metadata[SNAPSHOT]["why"]


@pytest.mark.parametrize("after", [0.0, 0.5])
def test_flush_writes_a_due_snapshot_while_nothing_comes(tmp_path, after):
    now = [0]
    box = BlackBox(str(tmp_path / "f.mcap"), seconds=1.0, max_bytes=10**9,
                   triggers=("collision",), after=after, event_key=EVENTS,
                   clock=lambda: now[0])
    _feed(box, 31, {30: "collision"})
    if after:
        assert box.files == []
        now[0] = 11 * S + int(after * S) + 1  # the loop went quiet; the wall clock goes on
        box.flush()
    assert len(box.files) == 1


def test_the_recorders_flags_make_a_black_box_or_refuse_in_one_line(tmp_path):
    import logging

    from roboinfant.recording.recorder import RecorderConfig, open_writer
    cfg = RecorderConfig(output=str(tmp_path / "b.mcap"), snapshot=3.0, snapshot_mb=64,
                         snapshot_on=("collision", "contact"), snapshot_after=1.0)
    cfg.validate()
    out, box = open_writer(cfg, {"robot": "r7"}, logging.getLogger("test"))
    assert isinstance(box, BlackBox) and (box.seconds, box.max_bytes) == (3.0, 64_000_000)
    assert box.triggers == ("collision", "contact") and box.after == 1.0
    assert box.event_key == "infant/r7/sim/event" and not (tmp_path / "b.mcap").exists()
    for bad, says in (({"snapshot": 2.0, "snapshot_on": ("crash",)}, "not a world event"),
                      ({"snapshot_on": ("collision",), "snapshot": 0.0}, "only with --snapshot"),
                      ({"snapshot": 2.0, "max_size": 10.0}, "not with --max-size"),
                      ({"snapshot": 2.0, "snapshot_mb": 0.5}, "--snapshot-mb in 1..65536")):
        with pytest.raises(ValueError, match=says):
            RecorderConfig(output=str(tmp_path / "x.mcap"), **bad).validate()


def test_a_snapshot_is_written_in_the_writers_turn_and_refused_without_a_black_box(tmp_path):
    import queue
    import threading

    from roboinfant.recording.recorder import Pause, drain, snapshot
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    plain = record.RecordingWriter(str(tmp_path / "plain.mcap"))
    reply = snapshot(inbox, plain, Pause(inbox, EVENTS, plain), timeout=1.0)
    assert not reply.ok and "--snapshot" in reply.error
    plain.close()
    box = BlackBox(str(tmp_path / "w.mcap"), seconds=5.0, max_bytes=10**9)
    for k in range(10):
        inbox.put((FRAMES, _frame(k), 10 * S + k * S // FPS))
    writer = threading.Thread(target=drain, args=(inbox, box, 0.5))
    writer.start()
    reply = snapshot(inbox, box, Pause(inbox, EVENTS, box), timeout=10.0)
    inbox.put(None)
    writer.join()
    assert reply.ok and reply.file == str(tmp_path / "w.snapshot-0000.mcap")
    assert _frames_of(reply.file) == list(range(10))  # everything queued before the question
