"""Run `roboinfant up` as a real process tree and watch it through a real zenoh session."""

from __future__ import annotations

import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections import defaultdict

import zenoh

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus


def free_endpoint() -> str:
    """A loopback TCP endpoint with a port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def run_together(commands: dict[str, list[str]], timeout: float
                 ) -> dict[str, subprocess.CompletedProcess]:
    """Run the commands at once (a pixel run beside its bus run: the one computes while the
    other waits on the bus); each one's result. Every process is stopped and waited for."""
    procs = {k: subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True) for k, argv in commands.items()}
    out = {}
    try:
        for k, p in procs.items():
            stdout, stderr = p.communicate(timeout=timeout)
            out[k] = subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr)
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.communicate()
    return out


def own_mounts(mount: str) -> tuple[str, ...]:
    """The prefix that runs a command in a mount namespace of its own where ``mount`` (sh) is
    done first (a /dev/shm of its own, say); needs root and unshare(1)."""
    return ("unshare", "-m", "--propagation", "private", "sh", "-c", f'{mount} && exec "$@"',
            "sh")


def alive(pid: int) -> bool:
    """True while a process exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


class Up:
    """`roboinfant up` in a subprocess: its output lines, the pids it started, a client session."""

    def __init__(self, *args: str, ready_timeout: float = 120.0, listen: str | None = None,
                 connect: str | None = None, certs: str | None = None,
                 prefix: tuple[str, ...] = (), monitor: bool = False,
                 standby: bool = False) -> None:
        """``connect``: join the router there (a host of a multi-host graph) instead of
        embedding one on ``listen`` (default: a free loopback port); ``certs``: a secured
        bus (the test's sessions show the observer's certificate); ``prefix``: run it under
        e.g. ``ip netns exec NAME``; ``monitor``: with up's status block; ``standby``: with
        up's warm standbys (also when ``args`` set them): a test of something else runs
        without them, which spares two cores a second copy of every service's imports (a
        restart then starts its service from nothing, as `--no-standby` says)."""
        self.endpoint = connect or listen or free_endpoint()
        self.certs = certs
        if certs:
            self.endpoint = "tls/" + self.endpoint.split("/", 1)[1]
        where = ["--connect", connect] if connect else ["--listen", self.endpoint]
        if not standby and not {"--standby-after", "--no-standby"} & set(args):
            args = (*args, "--no-standby")
        self.argv = [*prefix, sys.executable, "-u", "-m", "roboinfant.cli", "up", *args, *where,
                     "--monitor" if monitor else "--no-monitor",
                     *(["--certs", certs] if certs else [])]
        self.ready_timeout = ready_timeout
        self.lines: list[str] = []
        self.stamps: list[float] = []  # when each line came (monotonic)
        self.cond = threading.Condition()
        self.proc: subprocess.Popen | None = None
        self.sessions: list[zenoh.Session] = []

    def __enter__(self) -> Up:
        self.proc = subprocess.Popen(self.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, bufsize=1, stdin=subprocess.DEVNULL)
        threading.Thread(target=self._pump, daemon=True).start()
        try:
            self.wait_line(r"\[launcher\] ready:", self.ready_timeout)
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _pump(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        for line in self.proc.stdout:
            with self.cond:
                self.stamps.append(time.monotonic())
                self.lines.append(line.rstrip("\n"))
                self.cond.notify_all()

    def when(self, pattern: str, start: int = 0) -> float:
        """When the first output line matching ``pattern`` (from ``start``) came (monotonic)."""
        rx = re.compile(pattern)
        with self.cond:
            return next(t for ln, t in zip(self.lines[start:], self.stamps[start:], strict=True)
                        if rx.search(ln))

    def children(self) -> list[int]:
        """The pids whose parent is the launcher, now (its services and standbys)."""
        assert self.proc is not None
        out = []
        for d in os.listdir("/proc"):
            if d.isdigit():
                try:
                    with open(f"/proc/{d}/stat") as fh:
                        fields = fh.read().rsplit(")", 1)[1].split()
                except (FileNotFoundError, ProcessLookupError):
                    continue
                if int(fields[1]) == self.proc.pid and fields[0] != "Z":
                    out.append(int(d))
        return out

    def last_line(self, pattern: str) -> int:
        """The index of the last output line so far matching ``pattern`` (0 when none does)."""
        rx = re.compile(pattern)
        with self.cond:
            return max((i for i, ln in enumerate(self.lines) if rx.search(ln)), default=0)

    def wait_line(self, pattern: str, timeout: float, start: int = 0) -> re.Match:
        """Wait for an output line matching ``pattern`` (from line index ``start``)."""
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self.cond:
            i = start
            while True:
                while i < len(self.lines):
                    m = rx.search(self.lines[i])
                    if m:
                        return m
                    i += 1
                left = deadline - time.monotonic()
                if left <= 0 or (self.proc is not None and self.proc.poll() is not None
                                 and i >= len(self.lines)):
                    tail = "\n".join(self.lines[-30:])
                    raise AssertionError(f"no line matching {pattern!r}; last lines:\n{tail}")
                self.cond.wait(timeout=min(left, 0.2))

    def pids(self) -> dict[str, list[int]]:
        """Every pid the launcher started, per service, in order."""
        out: dict[str, list[int]] = defaultdict(list)
        with self.cond:
            for line in self.lines:
                m = re.search(r"\[launcher\] started (\w+) pid=(\d+)", line)
                if m:
                    out[m.group(1)].append(int(m.group(2)))
        return out

    def session(self) -> zenoh.Session:
        """A client session on the launcher's router (closed at exit)."""
        s = bus.open_session(bus.BusConfig(connect=(self.endpoint,), certs=self.certs,
                                           identity="observer" if self.certs else ""))
        self.sessions.append(s)
        return s

    def stop(self, sig: int = signal.SIGINT, timeout: float = 10.0) -> int:
        """Signal the launcher and wait for it; its exit code."""
        assert self.proc is not None
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:  # say what it was doing, then let __exit__ clean up
            with self.cond:
                tail = "\n".join(self.lines[-30:])
            raise AssertionError(f"up did not exit within {timeout} s of signal {sig}; last "
                                 f"lines:\n{tail}") from None

    def __exit__(self, *exc: object) -> None:
        for s in self.sessions:
            s.close()
        self.sessions.clear()
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for pids in self.pids().values():  # never leave a child behind, even on failure
            for pid in pids:
                if alive(pid):
                    os.kill(pid, signal.SIGKILL)


class Collector:
    """Decoded messages of some streams, collected by a real subscriber."""

    def __init__(self, session: zenoh.Session, streams: list[str], robot: str = "r0") -> None:
        self.msgs: dict[str, list[msgs.Message]] = defaultdict(list)
        self.inbox: queue.SimpleQueue = queue.SimpleQueue()
        self.cond = threading.Condition()
        self.subs = []
        for st in streams:
            cls = topics.lookup(st).msg

            def cb(sample: zenoh.Sample, _st: str = st, _cls=cls) -> None:
                try:
                    m = msgs.decode(sample.payload.to_bytes(), _cls)
                except msgs.MessageError:
                    return
                with self.cond:
                    self.msgs[_st].append(m)
                    self.cond.notify_all()
            self.subs.append(session.declare_subscriber(topics.key(st, robot), cb))

    def wait(self, pred, timeout: float = 30.0) -> None:
        """Wait until ``pred(msgs)`` is true."""
        deadline = time.monotonic() + timeout
        with self.cond:
            while not pred(self.msgs):
                left = deadline - time.monotonic()
                if left <= 0:
                    counts = {k: len(v) for k, v in self.msgs.items()}
                    raise AssertionError(f"condition not met in {timeout} s; have {counts}")
                self.cond.wait(timeout=min(left, 0.2))

    def snapshot(self, stream: str) -> list[msgs.Message]:
        with self.cond:
            return list(self.msgs[stream])

    def close(self) -> None:
        for s in self.subs:
            s.undeclare()


def health_of(up: Up, service: str, pred, timeout: float = 15.0,
              robot: str = "r0") -> msgs.Health:
    """Wait for a health message of ``service`` (of ``robot``) satisfying ``pred``."""
    col = Collector(up.session(), [f"{service}/health"], robot)
    try:
        col.wait(lambda m: any(pred(h) for h in m[f"{service}/health"]), timeout)
        return next(h for h in col.snapshot(f"{service}/health") if pred(h))
    finally:
        col.close()


def cmdline(pid: int, timeout: float = 5.0) -> list[bytes]:
    """A live process's command line, from /proc. A process just started may show an empty
    one for a moment (its exec has closed the launcher's pipe but not yet set up its
    arguments): read again until it has one, for ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while True:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            got = fh.read()
        if got or time.monotonic() > deadline:
            return got.split(b"\0")
        time.sleep(0.01)


def kill_each_and_see_it_back(up: Up, victims: tuple[str, ...]) -> None:
    """kill -9 each service in turn: the launcher starts it again with exactly the command line
    it first had, and the learner proposes pursuit moves again (not all stops) afterwards."""
    col = Collector(up.session(), ["behavior/pursuit", "arbiter/action"])
    try:
        col.wait(lambda m: len(m["arbiter/action"]) >= 50, timeout=120)
        for victim in victims:
            old = up.pids()[victim][-1]
            first = cmdline(old)
            start = len(up.lines)
            os.kill(old, signal.SIGKILL)
            new = int(up.wait_line(rf"\[launcher\] started {victim} pid=(\d+)", 30,
                                   start).group(1))
            assert cmdline(new) == first, (f"{victim} came back with other flags: "
                                           f"{cmdline(new)}; the launcher said:\n"
                                           + "\n".join(up.lines[start:][-30:]))
            n = len(col.snapshot("behavior/pursuit"))
            col.wait(lambda m, n=n: sum(p.action != 12 for p in m["behavior/pursuit"][n:]) >= 20,
                     timeout=90)  # the learner moves again: its policy is loaded
    finally:
        col.close()


__all__ = ["Up", "Collector", "health_of", "alive", "free_endpoint", "cmdline",
           "kill_each_and_see_it_back"]
