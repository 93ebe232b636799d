"""A replay you can steer: pause and resume, a step of one message (or of one frame) while
paused, a seek, and the rate, from the terminal's keys or over the bus (replay/pause,
replay/resume, replay/seek, replay/rate). ``Steering`` holds the state the replay loop reads;
``KEYS`` maps a key's bytes to what it does; ``read_keys`` is the terminal's thread.
"""

from __future__ import annotations

import os
import sys
import threading
from collections.abc import Callable
from typing import TextIO

SEEK_S = 5.0  # a seek key's jump, s
RATES = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)  # what + and - step through


class Steering:
    """Paused or playing, at what rate, the steps asked for while paused and a seek asked for;
    every change wakes the replay loop (``wait``) and is shown on the status line."""

    def __init__(self, rate: float = 1.0, paused: bool = False,
                 status: TextIO | None = None, length: float = 0.0) -> None:
        self.rate, self.paused, self.steps = rate, paused, 0
        self.seek_to: float | None = None
        self.now, self.length = 0.0, length  # the timeline's time of the last message sent
        self.status, self._cond = status, threading.Condition()
        self.changed = 0  # counts changes (the loop re-anchors its clock on each)

    def _change(self) -> None:
        self.changed += 1
        self._cond.notify_all()

    def toggle(self) -> None:
        """Space: pause, or resume."""
        with self._cond:
            self.paused = not self.paused
            self.steps = 0
            self._change()
        self.show()

    def pause(self) -> bool:
        """Pause (False if it was paused)."""
        with self._cond:
            was, self.paused, self.steps = self.paused, True, 0
            self._change()
        self.show()
        return not was

    def resume(self) -> bool:
        """Resume (False if it was playing)."""
        with self._cond:
            was, self.paused = self.paused, False
            self._change()
        self.show()
        return was

    def step(self) -> bool:
        """→ while paused: one message (or one frame) more; False when playing."""
        with self._cond:
            if not self.paused:
                return False
            self.steps += 1
            self._change()
        return True

    def seek(self, seconds: float, relative: bool = False) -> float:
        """Go to ``seconds`` of the timeline (``relative``: from now); where it will be."""
        with self._cond:
            target = max(0.0, self.now + seconds if relative else seconds)
            self.seek_to = target
            self._change()
        return target

    def set_rate(self, rate: float) -> None:
        """Play at ``rate`` times recorded speed (ValueError unless 0 < rate <= 1000)."""
        if not 0 < rate <= 1000:
            raise ValueError(f"rate {rate:g}: must be in (0, 1000]")
        with self._cond:
            self.rate = rate
            self._change()
        self.show()

    def faster(self) -> None:
        """+: the next rate up."""
        self.set_rate(next((r for r in RATES if r > self.rate), self.rate))

    def slower(self) -> None:
        """-: the next rate down."""
        self.set_rate(next((r for r in reversed(RATES) if r < self.rate), self.rate))

    def take_seek(self) -> float | None:
        """The seek asked for, once."""
        with self._cond:
            target, self.seek_to = self.seek_to, None
            return target

    def take_step(self) -> bool:
        """One of the steps asked for, if any."""
        with self._cond:
            if self.steps > 0:
                self.steps -= 1
                return True
            return False

    def wait(self, seconds: float, stop: threading.Event) -> None:
        """Wait up to ``seconds`` (at most 0.2 s), or until anything changes or ``stop``."""
        with self._cond:
            if not stop.is_set():
                self._cond.wait(timeout=max(0.0, min(seconds, 0.2)))

    def at(self, now: float) -> None:
        """The timeline's time of the message just sent."""
        self.now = now

    def line(self) -> str:
        """The status line: the time, the rate and the state."""
        state = "paused" if self.paused else "playing"
        of = f" / {self.length:.2f} s" if self.length else ""
        return f"{self.now:8.2f} s{of}  rate {self.rate:g}x  {state}"

    def show(self) -> None:
        """Redraw the status line (on the terminal only)."""
        if self.status is not None:
            self.status.write("\r" + self.line() + "   ")
            self.status.flush()


def _seek_by(seconds: float) -> Callable[[Steering], None]:
    return lambda s: s.seek(seconds, relative=True)


# a key's bytes (as a terminal in cbreak mode sends them) -> what it does
KEYS: dict[bytes, Callable[[Steering], object]] = {
    b" ": Steering.toggle,
    b"\x1b[C": Steering.step,  # →: one step while paused
    b"\x1b[1;2C": _seek_by(SEEK_S), b"\x1b[1;2D": _seek_by(-SEEK_S),  # shift+→, shift+←
    b"]": _seek_by(SEEK_S), b"[": _seek_by(-SEEK_S),
    b"+": Steering.faster, b"=": Steering.faster, b"-": Steering.slower,
}


def press(steering: Steering, key: bytes) -> bool:
    """Do what ``key`` does (False: not a key of ours)."""
    action = KEYS.get(key)
    if action is None:
        return False
    action(steering)
    steering.show()
    return True


def split_keys(data: bytes) -> list[bytes]:
    """The keys in what a terminal sent: escape sequences kept whole."""
    out, i = [], 0
    while i < len(data):
        if data[i:i + 1] == b"\x1b":
            for seq in sorted((k for k in KEYS if k.startswith(b"\x1b")), key=len, reverse=True):
                if data.startswith(seq, i):
                    out.append(seq)
                    i += len(seq)
                    break
            else:
                j = i + 1  # an escape sequence of no key of ours: up to its final byte
                while j < len(data) and not (0x40 <= data[j] <= 0x7E and j > i + 1):
                    j += 1
                out.append(data[i:j + 1])
                i = j + 1
        else:
            out.append(data[i:i + 1])
            i += 1
    return out


def read_keys(steering: Steering, stop: threading.Event, fd: int | None = None) -> None:
    """The terminal's thread: its keys, in cbreak mode (restored when ``stop`` is set)."""
    import select
    import termios
    import tty
    fd = sys.stdin.fileno() if fd is None else fd
    saved = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd)
        while not stop.is_set():
            ready, _, _ = select.select([fd], [], [], 0.1)
            if not ready:
                continue
            data = os.read(fd, 64)
            if not data:
                return
            for key in split_keys(data):
                press(steering, key)
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def show_every(steering: Steering, stop: threading.Event, period: float = 0.25) -> None:
    """Redraw the status line while the replay runs."""
    while not stop.wait(period):
        steering.show()


def answer(steering: Steering, name: str, payload: bytes) -> bytes:
    """The reply to a bus query of the replay (replay/pause, resume, seek, rate)."""
    from roboinfant.messages import msgs
    req = (msgs.decode(payload, msgs.ReplayRequest) if payload else
           msgs.ReplayRequest(t=0.0, seq=0, frame_seq=-1))
    ok, error, where = True, "", steering.now
    if name == "replay/pause":
        ok = steering.pause()
        error = "" if ok else "already paused"
    elif name == "replay/resume":
        ok = steering.resume()
        error = "" if ok else "not paused"
    elif name == "replay/seek":
        where = steering.seek(req.seconds)
    elif name == "replay/rate":
        try:
            steering.set_rate(req.rate)
        except ValueError as exc:
            ok, error = False, str(exc)
    else:
        ok, error = False, f"{name}: not a question of the replay"
    return msgs.encode(msgs.ReplayReply(t=0.0, seq=0, frame_seq=-1, ok=ok,
                                        paused=steering.paused, time=where,
                                        rate=steering.rate, error=error))
