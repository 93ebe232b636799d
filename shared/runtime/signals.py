"""Stop signals (SIGINT, SIGTERM) acted on outside the signal handler.

A Python signal handler runs on the main thread between two bytecodes, possibly while that thread
holds a lock: inside ``Event.wait``, a logging handler's write, a buffered ``print``. If the
handler then calls ``Event.set`` or logs, it waits on a lock its own thread holds, for ever (a
launcher hung that way on Ctrl-C). Here the handler only writes the signal's number to a pipe; a
watcher thread reads it and runs the callback, where taking locks is safe.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    """Call ``on_signal(signum)`` from a watcher thread for each stop signal received, while
    started (``with StopSignals(fn):`` or ``start()``/``close()``)."""

    def __init__(self, on_signal: Callable[[int], object],
                 signals: tuple[int, ...] = STOP_SIGNALS) -> None:
        self.on_signal = on_signal
        self.signals = signals
        self._old: dict[int, object] = {}
        self._r = self._w = -1
        self._thread: threading.Thread | None = None

    def start(self) -> StopSignals:
        """Install the handlers (call from the main thread); this object."""
        self._r, self._w = os.pipe()
        os.set_blocking(self._w, False)  # a flood of signals drops bytes, never blocks
        self._thread = threading.Thread(target=self._watch, name="stop-signals", daemon=True)
        self._thread.start()
        self._old = {s: signal.signal(s, self._handle) for s in self.signals}
        return self

    def _handle(self, signum: int, _frame: object) -> None:
        if self._w < 0:  # closed off the main thread: the handler stays, the pipe is gone
            return
        try:
            os.write(self._w, bytes([signum]))
        except OSError:  # the pipe is full (the watcher has enough to do) or already closed
            pass

    def _watch(self) -> None:
        while True:
            try:
                data = os.read(self._r, 64)
            except OSError:
                return
            if not data:
                return
            for signum in data:
                try:
                    self.on_signal(signum)
                except Exception as exc:  # the callback's bug must not end the watching
                    print(f"stop signal {signum}: {type(exc).__name__}: {exc}", file=sys.stderr)

    def close(self) -> None:
        """Put the previous handlers back, stop and join the watcher (idempotent)."""
        if threading.current_thread() is threading.main_thread():
            for s, h in self._old.items():
                # None: the handler before was not set from Python (put back the default)
                signal.signal(s, h if h is not None else signal.SIG_DFL)
            self._old.clear()
        if self._w >= 0:
            os.close(self._w)
            self._w = -1
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self._r >= 0:
            os.close(self._r)
            self._r = -1

    def __enter__(self) -> StopSignals:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
