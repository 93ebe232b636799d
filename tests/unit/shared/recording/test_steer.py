"""The replay's steering: each key does what the help says, escape sequences are read whole, the
bus's questions change the same state, and a bad one is an error reply."""

import io
import threading

import pytest

from roboinfant.messages import msgs
from roboinfant.recording import steer
from roboinfant.recording.replay import ReplayPlan, _gate


def test_each_key_does_what_it_says():
    out = io.StringIO()
    s = steer.Steering(1.0, status=out)
    assert steer.split_keys(b" \x1b[C]\x1b[1;2D+-x\x1b[A") == [
        b" ", b"\x1b[C", b"]", b"\x1b[1;2D", b"+", b"-", b"x", b"\x1b[A"]
    assert steer.press(s, b" ") and s.paused
    assert steer.press(s, b"\x1b[C") and s.steps == 1  # a step while paused
    s.at(12.0)
    steer.press(s, b"]")
    assert s.take_seek() == 17.0
    steer.press(s, b"\x1b[1;2D")
    assert s.take_seek() == 7.0
    steer.press(s, b"[")
    s.at(3.0)
    steer.press(s, b"\x1b[1;2D")
    assert s.take_seek() == 0.0  # never before the start
    steer.press(s, b"+")
    steer.press(s, b"+")
    assert s.rate == 4.0
    steer.press(s, b"-")
    assert s.rate == 2.0
    assert not steer.press(s, b"x") and not steer.press(s, b"\x1b[A")
    steer.press(s, b" ")
    assert not s.paused and s.steps == 0 and not s.step()  # no step while playing
    assert "rate 2x  playing" in out.getvalue().splitlines()[-1].split("\r")[-1]


def test_the_bus_questions_steer_the_same_state_and_a_bad_one_is_refused():
    s = steer.Steering(1.0)
    def ask(name, req=None):
        payload = msgs.encode(req) if req is not None else b""
        return msgs.decode(steer.answer(s, name, payload), msgs.ReplayReply)
    assert ask("replay/pause").paused and ask("replay/pause").error == "already paused"
    got = ask("replay/seek", msgs.ReplayRequest(t=0.0, seq=0, frame_seq=-1, seconds=9.5))
    assert got.ok and got.time == 9.5 and s.take_seek() == 9.5
    got = ask("replay/rate", msgs.ReplayRequest(t=0.0, seq=0, frame_seq=-1, rate=0.0))
    assert not got.ok and "rate 0" in got.error and s.rate == 1.0
    assert ask("replay/resume").ok and not s.paused
    with pytest.raises(msgs.MessageError):
        steer.answer(s, "replay/seek", b"\x00junk")  # the replay's handler replies the error


def test_paused_holds_a_message_a_step_lets_one_go_and_a_seek_is_said():
    plan = ReplayPlan("x.mcap")
    stop = threading.Event()
    s = steer.Steering(1.0, paused=True)
    done = []
    t = threading.Thread(target=lambda: done.append(_gate(s, plan, 1.0, None, stop)[0]))
    t.start()
    t.join(0.5)
    assert t.is_alive() and not done  # paused: held
    s.step()
    t.join(2.0)
    assert done == ["step"]
    s.seek(4.0)
    assert _gate(s, plan, 1.0, None, stop)[0] == "seek"
    s.take_seek()
    s.resume()
    assert _gate(s, ReplayPlan("x.mcap", fast=True), 1.0, None, stop)[0] == "send"
