"""restart-recovery: kill -9 each service of `up babyhood` (the lockstep loop) in turn, first with
nothing beside it, then with two busy processes beside it, and time each kill to the loop back at
half its rate: the first 0.2 s bin of wheel commands after the kill that holds half the commands
of a bin before it. Each kill waits for the victim's warm standby (`up --standby-after`): the
restart a run longer than that gets. A third condition, loaded and without standbys
(`--no-standby`), shows what they buy. The conditions alternate, ``--repeats`` runs each.
Prints one line per kill and a BENCH line per condition: the median of each run's worst
recovery (``ours``), with its spread, against the target of 1.5 s (``baseline``), so
``ratio`` >= 1 meets it.

A real crash does not wait for a standby: the early-kill lines (``restart-recovery-at-Ns``)
kill the tracker N s after ready (0, 2, 5, 10, 12) with two busy processes beside it and the
default ``--standby-after`` (10 s), before its standby exists, while it warms, and after;
each kill in a run of its own, the kill times alternating.

    python -m benchmarks.bench_restart [--services world_sim,tracker,...] [--repeats 5]
        [--kill-at 0,2,5,10,12] [--victim tracker]
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import threading
import time

from benchmarks.common import report
from roboinfant.messages import topics
from tests.integration.harness import Up

BIN = 0.2  # s
TARGET = 1.5  # s, issue 30's
SERVICES = ("world_sim", "tracker", "learner", "arbiter", "motor")


class Wheels:
    """The arrival time of every wheel command (a real subscriber)."""

    def __init__(self, session) -> None:
        self.times: list[float] = []
        self.lock = threading.Lock()
        self.sub = session.declare_subscriber(topics.key("motor/wheels"), self._on)

    def _on(self, _sample) -> None:
        with self.lock:
            self.times.append(time.monotonic())

    def bins(self, start: float, end: float) -> list[int]:
        """Commands per BIN from ``start`` to ``end``."""
        with self.lock:
            ts = [t for t in self.times if start <= t < end]
        out = [0] * max(1, int((end - start) / BIN))
        for t in ts:
            k = int((t - start) / BIN)
            if k < len(out):
                out[k] += 1
        return out

    def steady(self, seconds: float = 2.0, timeout: float = 60.0, since: float = 0.0) -> None:
        """Wait until every bin of the last ``seconds`` held commands (the loop runs), those
        seconds all after ``since``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            now = time.monotonic()
            with self.lock:
                old = bool(self.times) and self.times[0] <= now - seconds
            if old and now - seconds >= since and min(self.bins(now - seconds, now)) > 0:
                return
            time.sleep(BIN)
        raise RuntimeError(f"the loop did not run steadily for {seconds} s")

    def close(self) -> None:
        self.sub.undeclare()


def recovery(up: Up, wheels: Wheels, victim: str, standby: bool,
             timeout: float = 20.0) -> float:
    """Seconds from the kill of ``victim`` (once its standby is there) to the first bin at
    half the rate before it."""
    if standby:
        up.wait_line(rf"\[launcher\] standby {victim} pid=\d+ warm", 60,
                     up.last_line(rf"\[launcher\] started {victim} pid="))
        wheels.steady()  # the standby's own start is over
    now = time.monotonic()
    before = statistics.median(wheels.bins(now - 2.0, now))
    pid = up.pids()[victim][-1]
    t_kill = time.monotonic()
    os.kill(pid, signal.SIGKILL)
    deadline = t_kill + timeout
    while time.monotonic() < deadline:
        time.sleep(BIN)
        counts = wheels.bins(t_kill, time.monotonic())
        # the first bins hold the commands already on their way; count only after a dip
        for k, n in enumerate(counts):
            if k > 0 and n >= before / 2 and min(counts[:k]) < before / 2:
                return (k + 1) * BIN
    raise RuntimeError(f"the loop did not come back to half its rate within {timeout} s of "
                       f"killing {victim}")


def run(services: tuple[str, ...], busy: int, standby: bool = True) -> list[float]:
    """Each service killed once, with ``busy`` spinning processes beside the graph."""
    spin = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    flags = ("--standby-after", "0.5") if standby else ("--no-standby",)
    try:
        with Up("babyhood", "--duration", "600", "--max-restarts", "20", *flags) as up:
            wheels = Wheels(up.session())
            try:
                wheels.steady()  # the rate before the first kill
                out = []
                for victim in services:
                    secs = recovery(up, wheels, victim, standby)
                    print(f"restart-recovery: {victim} killed, loop at half its rate after "
                          f"{secs:.1f} s ({busy} busy processes beside it"
                          f"{'' if standby else ', no standby'})", flush=True)
                    out.append(secs)
                    wheels.steady()  # its rate again before the next kill
            finally:
                wheels.close()
            up.stop()
        return out
    finally:
        for p in spin:
            p.kill()
            p.wait()


def early(kill_at: float, victim: str, busy: int = 2) -> tuple[float, str]:
    """One run of `up babyhood` (default standbys), ``victim`` killed ``kill_at`` s after
    ready with ``busy`` spinning processes beside it: seconds to the first bin at half the rate
    the loop runs at once it is steady again, and how the launcher restarted it."""
    spin = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    try:
        with Up("babyhood", "--duration", "600", "--max-restarts", "20") as up:
            wheels = Wheels(up.session())
            try:
                ready = up.when(r"\[launcher\] ready:")
                time.sleep(max(0.0, ready + kill_at - time.monotonic()))  # the schedule
                start = len(up.lines)
                t_kill = time.monotonic()
                os.kill(up.pids()[victim][-1], signal.SIGKILL)
                how = up.wait_line(rf"\[launcher\] started {victim} pid=\d+(.*)$", 30,
                                   start).group(1).strip() or "(cold)"
                back = up.when(rf"\[launcher\] started {victim} pid=", start)
                # back, and steady for 2 s after its restart: the rate to come back to half of
                wheels.steady(since=back + 1.0)
                now = time.monotonic()
                rate = statistics.median(wheels.bins(now - 2.0, now))
                counts = wheels.bins(t_kill, now)
                secs = next(((k + 1) * BIN for k, n in enumerate(counts)
                             if k > 0 and n >= rate / 2 and min(counts[:k]) < rate / 2), BIN)
                text = "\n".join(up.lines[start:])
                if "restart 2/" in text:
                    how += ", restarted twice"
            finally:
                wheels.close()
            up.stop()
        return secs, how
    finally:
        for p in spin:
            p.kill()
            p.wait()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--services", default=",".join(SERVICES))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--kill-at", default="0,2,5,10,12",
                    help="the early-kill lines: seconds after ready ('' for none)")
    ap.add_argument("--victim", default="tracker", help="the early-kill lines' service")
    args = ap.parse_args(argv)
    services = tuple(s for s in args.services.split(",") if s)
    conditions = {"busy0": (0, True), "busy2": (2, True), "busy2-cold": (2, False)}
    worst: dict[str, list[float]] = {name: [] for name in conditions if services}
    kill_at = [float(k) for k in args.kill_at.split(",") if k]
    at: dict[float, list[float]] = {k: [] for k in kill_at}
    for _ in range(args.repeats):  # the conditions alternating
        for name, (busy, standby) in conditions.items():
            if services:
                worst[name].append(max(run(services, busy, standby)))
        for k in kill_at:
            secs, how = early(k, args.victim)
            print(f"restart-recovery: {args.victim} killed {k:g} s after ready, loop at half "
                  f"its rate after {secs:.1f} s (2 busy processes beside it; started {how})",
                  flush=True)
            at[k].append(secs)
    for name, times in worst.items():
        report(f"restart-recovery-{name}", times, [TARGET] * len(times), "s",
               higher_is_better=False)
    for k, times in at.items():
        report(f"restart-recovery-at-{k:g}s", times, [TARGET] * len(times), "s",
               higher_is_better=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
