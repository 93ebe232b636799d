"""The recorder's writer loop: a chunk flushed at least every flush period, whatever comes."""

import queue

from roboinfant.recording.recorder import RecorderConfig, drain


class Clock:
    """Fake monotonic time that moves only when a message is taken or a wait runs out."""

    def __init__(self) -> None:
        self.now = 0.0


class Inbox:
    """Messages due at fake times (one every 0.04 s for 3 s, then silence, then the end);
    a get waits on the fake clock."""

    def __init__(self, clock: Clock) -> None:
        self.clock = clock
        self.due = [0.04 * k for k in range(1, 76)] + [6.0]

    def get(self, timeout: float):
        if not self.due:
            raise AssertionError("read past the end")
        if self.due[0] <= self.clock.now + timeout:
            self.clock.now = max(self.clock.now, self.due.pop(0))
            return None if not self.due else ("infant/r0/camera/frame", b"x", 0)
        self.clock.now += timeout
        raise queue.Empty


class Writer:
    def __init__(self, clock: Clock) -> None:
        self.clock, self.writes, self.flushes = clock, 0, []

    def write(self, *_item) -> None:
        self.writes += 1

    def flush(self) -> None:
        self.flushes.append(self.clock.now)


def test_a_chunk_is_flushed_at_least_every_documented_half_second():
    clock = Clock()
    writer = Writer(clock)
    period = RecorderConfig().flush_every
    assert period <= 0.5  # the documented most a killed recorder loses (README, --help)
    assert drain(Inbox(clock), writer, period, clock=lambda: clock.now) is None
    assert writer.writes == 75
    gaps = [b - a for a, b in zip([0.0, *writer.flushes], writer.flushes, strict=False)]
    assert len(writer.flushes) >= 10 and max(gaps) <= 0.5 + 0.05  # while messages come, and
    assert writer.flushes[-1] >= 5.4  # on through the silence, a flush every period


def test_a_failing_write_stops_the_loop_with_its_error():
    clock = Clock()

    class Full(Writer):
        def write(self, *_item) -> None:
            raise OSError(28, "No space left on device")
    err = drain(Inbox(clock), Full(clock), 0.5, clock=lambda: clock.now)
    assert isinstance(err, OSError) and err.errno == 28
