"""Pause and resume of a recording: while paused nothing is written and what comes is counted;
each change is a RecorderEvent in the file where it happened; a resume is no loss; `info`
lists the gaps; `replay --skip-gaps` leaves them out of the timeline; a bad request to the
queryable is refused, never fatal."""

import queue
import time

import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.recording import record, replay
from roboinfant.recording.recorder import Pause, drain

KEY = record.stream_key("motor/wheels")
FRAMES = record.stream_key("camera/frame")
EVENTS = record.stream_key("recorder/event")


def _wheels(k: int) -> bytes:
    return msgs.encode(msgs.WheelCommand(t=k / 30, seq=k, frame_seq=k, action=0, omega_r=0.0,
                                         omega_l=0.0, reason="action"), seq=k)


def _frame(k: int) -> bytes:
    return msgs.encode(msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                  image=np.full((24, 32), k, np.uint8)), seq=k)


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_a_pause_writes_nothing_counts_what_came_and_is_no_loss(tmp_path):
    path = str(tmp_path / "p.mcap")
    writer = record.RecordingWriter(path)
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    clock = Clock()
    pause = Pause(inbox, EVENTS, writer, clock=clock)
    for k in range(30):
        if k == 10:
            reply = pause.pause()
            assert reply.ok and reply.paused
            assert not pause.pause().ok and pause.pause().error == "already paused"
        if k == 20:
            clock.t += 2.5
            reply = pause.resume()
            assert reply.ok and not reply.paused
            assert pause.resume().error == "not paused"
        for key, data in ((FRAMES, _frame(k)), (KEY, _wheels(k))):
            if not pause.drop():
                inbox.put((key, data, time.time_ns()))  # receive time, as the recorder
    inbox.put(None)
    assert drain(inbox, writer, 0.5) is None
    writer.close()
    assert pause.dropped_all == 20 and not writer.seqs.lost  # the gap is no loss
    got = [(ch.topic, m) for ch, m in record.messages(path, None)]
    wheels = [msgs.decode(m.data).frame_seq for t, m in got if t == KEY]
    assert wheels == list(range(10)) + list(range(20, 30))
    events = [msgs.decode(m.data) for t, m in got if t == EVENTS]
    assert [e.kind for e in events] == ["pause", "resume"]
    assert events[1].paused_s == pytest.approx(2.5) and events[1].dropped == 20
    rec, stats = record.info(path)  # frames go in chunks of their own, ahead of the event:
    for key in (KEY, FRAMES):  # still no loss on either stream
        assert stats[key].count == 20 and not stats[key].seqs.lost and rec.problem is None
    (gap,) = record.gaps(path)
    assert gap.dropped == 20 and gap.resumed_ns > gap.paused_ns


def test_start_paused_and_the_queryables_answer_typed_and_refuse_junk(tmp_path):
    writer = record.RecordingWriter(str(tmp_path / "s.mcap"))
    inbox: queue.SimpleQueue = queue.SimpleQueue()
    pause = Pause(inbox, EVENTS, writer, paused=True)
    assert pause.paused and pause.drop()
    handle = pause.answer(pause.resume)
    reply = msgs.decode(handle(msgs.encode(msgs.RecorderRequest(t=0.0, seq=0, frame_seq=-1))),
                        msgs.RecorderReply)
    assert reply.ok and not reply.paused
    assert msgs.decode(pause.answer(pause.pause)(b""), msgs.RecorderReply).paused  # no payload
    with pytest.raises(msgs.MessageError):
        pause.answer(pause.resume)(b"\x00junk")  # the bus's queryable answers with the error
    writer.close()


def test_skip_gaps_leaves_the_pauses_out_of_the_timeline():
    s = 1_000_000_000
    gaps = record.gaps_of([(10 * s, _event("pause")), (14 * s, _event("resume")),
                           (20 * s, _event("pause")), (21 * s, _event("resume")),
                           (30 * s, _event("pause"))])
    assert [(g.paused_ns // s, None if g.resumed_ns is None else g.resumed_ns // s)
            for g in gaps] == [(10, 14), (20, 21), (30, None)]
    assert replay.skipped(5 * s, gaps) == 0
    assert replay.skipped(12 * s, gaps) == 2 * s  # within a pause: up to now
    assert replay.skipped(15 * s, gaps) == 4 * s
    assert replay.skipped(25 * s, gaps) == 5 * s
    assert replay.skipped(33 * s, gaps) == 8 * s


def _event(kind: str) -> msgs.RecorderEvent:
    return msgs.RecorderEvent(t=0.0, seq=0, frame_seq=-1, kind=kind, paused_s=0.0, dropped=0)
