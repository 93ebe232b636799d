"""Stop signals never deadlock the thread they interrupt (roboinfant.runtime.signals)."""

import signal
import subprocess
import sys
import textwrap
import threading

from roboinfant.runtime.signals import StopSignals

# The main thread spends nearly all its time inside Event.wait, holding the event's lock: a
# handler that called Event.set there would wait on that lock for ever (it did, 15 times in 20).
CHILD = textwrap.dedent("""
    import threading
    from roboinfant.cli.common import interruptible
    stop = threading.Event()
    handlers = interruptible(stop)
    print("ready", flush=True)
    while not stop.wait(0):
        pass
    handlers.close()
    print("stopped", flush=True)
""")


def test_a_signal_inside_event_wait_stops_the_loop_every_time():
    for _ in range(8):
        p = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
        try:
            assert p.stdout.readline().strip() == "ready"
            p.send_signal(signal.SIGINT)
            assert p.wait(timeout=10) == 0
            assert p.stdout.read().strip() == "stopped"
        finally:
            if p.poll() is None:
                p.kill()
            p.wait()
            p.stdout.close()


def test_the_callback_runs_off_the_main_thread_and_close_puts_the_old_handler_back():
    before = signal.getsignal(signal.SIGTERM)
    seen: list[tuple[int, str]] = []
    done = threading.Event()

    def on_signal(signum: int) -> None:
        seen.append((signum, threading.current_thread().name))
        done.set()

    with StopSignals(on_signal):
        assert signal.getsignal(signal.SIGTERM) is not before
        signal.raise_signal(signal.SIGTERM)
        assert done.wait(5)
    assert seen == [(signal.SIGTERM, "stop-signals")]
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_failing_callback_is_reported_and_the_watching_goes_on(capfd):
    calls: list[int] = []
    second = threading.Event()

    def on_signal(signum: int) -> None:
        calls.append(signum)
        if len(calls) == 1:
            raise RuntimeError("boom")
        second.set()

    with StopSignals(on_signal, signals=(signal.SIGUSR1,)):
        signal.raise_signal(signal.SIGUSR1)
        signal.raise_signal(signal.SIGUSR1)
        assert second.wait(5)
    assert calls == [signal.SIGUSR1, signal.SIGUSR1]
    assert "RuntimeError: boom" in capfd.readouterr().err
