"""`roboinfant up`: an embedded zenoh router and one OS process per service.

The launcher waits for every service's liveliness token, prefixes each child's log lines with its
name, restarts a crashed child (bounded, with backoff) from a warm standby process that has
already imported and warmed the service (so the restart skips that half second), and on
Ctrl-C, SIGTERM or the end of
``--duration`` stops every child within 3 s (SIGTERM, then SIGKILL) and waits for all of them.
Children run in their own sessions (a terminal's Ctrl-C reaches only the launcher) and get SIGTERM
if the launcher dies (PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import IO

import zenoh

from roboinfant.messages import topics
from roboinfant.runtime import bus, liveliness, shm
from roboinfant.runtime.service import (
    EXIT_CONFIG,
    EXIT_DISMISSED,
    EXIT_FINISHED,
    EXIT_REPLACED,
    STANDBY,
)
from roboinfant.runtime.signals import StopSignals
from roboinfant.tools.graph import Graph, ServiceSpec

SEEDED = {"world_sim", "learner"}
MAINS = {"recorder": "roboinfant.recording.recorder"}  # processes that are not a service's package
CLOCKED = {"world_sim", "motor"}
STOP_GRACE = 2.5  # seconds between SIGTERM and SIGKILL (the whole stop stays under 3 s)
RESTART_QUIET = 10.0  # s at most that warming standbys are paused for one restart


def service_flags(graph: Graph, spec: ServiceSpec, seed: int, extra: list[str]) -> list[str]:
    """A graph's service's own flags: the run's seed and the graph's clock where the service
    takes them, its flags in the graph, then ``extra`` (up's)."""
    flags = ["--seed", str(seed)] if spec.name in SEEDED else []
    if spec.name in CLOCKED:
        flags += ["--clock", graph.clock]
    return flags + list(spec.args) + extra


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def local_endpoint(endpoint: str) -> str:
    """Where this host's children reach a router listening on ``endpoint`` (a wildcard address
    is reached on the loopback, which the router's certificate names)."""
    proto, _, rest = endpoint.partition("/")
    host, _, port = rest.rpartition(":")
    if host in ("0.0.0.0", "[::]", "::"):
        return f"{proto}/127.0.0.1:{port}"
    return endpoint


@dataclass
class Child:
    """One running service process."""

    spec: ServiceSpec
    argv: list[str]
    proc: subprocess.Popen | None = None
    restarts: int = 0
    next_start: float = 0.0
    reader: threading.Thread | None = None
    exits: list[int] = field(default_factory=list)
    # its warm standby: the same command, imported and warmed, waiting on its stdin for "go"
    spare: subprocess.Popen | None = None
    spare_reader: threading.Thread | None = None
    spare_due: float = float("inf")
    spare_ready: int | None = None  # the pipe its standby says "warm" on, until it has
    spare_paused: bool = False  # its warming standby is stopped (SIGSTOP) while one restarts
    restarting: float | None = None  # when its restart began, until its new token is heard


class Launcher:
    """Starts, watches, restarts and stops the processes of one graph."""

    def __init__(self, graph: Graph, endpoint: str, robot: str = "r0", seed: int = 0,
                 max_restarts: int = 5, ready_timeout: float = 60.0,
                 out: IO[str] | None = None, extra: dict[str, list[str]] | None = None,
                 record: str | None = None, router: bool = True,
                 everyone: tuple[str, ...] | None = None, host: str | None = None,
                 zenoh_config: str | None = None, certs: str | None = None,
                 peers: bool | None = None, standby_after: float | None = None,
                 shared_memory: bool = True) -> None:
        """``graph`` is this host's share; ``router``: run the embedded router listening on
        ``endpoint`` (else join the router there); ``everyone``: the services of the whole
        graph, on every host (a recording's world_sim waits for them all); ``peers``: the
        services meet as zenoh peers, directly, not through the router (None: when this host
        runs the router and the bus is neither secured nor configured by a file);
        ``standby_after``: seconds after ready (and after a standby took over) before each
        service gets a warm standby to restart from (None: none; a short run never pays for
        them); ``shared_memory``: large messages through /dev/shm between this host's
        processes (False: ``--no-shm`` for every one of them)."""
        self.graph, self.endpoint, self.robot = graph, endpoint, robot
        self.shared_memory = shared_memory
        self.router, self.host, self.zenoh_config = router, host, zenoh_config
        self.certs = certs  # a secured bus: mutual TLS, the router enforcing access control
        if peers is None:
            peers = router and not certs and not zenoh_config
        elif peers and (certs or not router):
            raise ValueError("services meet as peers only on the router's host of an unsecured "
                             "bus: " + ("a secured bus runs its services as clients (the "
                                        "router's access control sees only what passes "
                                        "through it)" if certs else
                                        f"host {host} joins the router: its services are "
                                        "clients (peers tell each other loopback addresses)"))
        self.peers, self.standby_after = peers, standby_after
        self.max_restarts, self.ready_timeout = max_restarts, ready_timeout
        self.signalled: int | None = None  # the signal that stopped the run, if one did
        self.out = out or sys.stdout
        self.stop_event = threading.Event()
        self._lock = threading.Lock()
        extra = {k: list(v) for k, v in (extra or {}).items()}
        specs = list(graph.services)
        if record:
            specs.insert(0, ServiceSpec("recorder", ("-o", record, "--graph", graph.name,
                                                     "--seed", str(seed))))
        if record or any(s.module for s in graph.services):  # frame 0 waits for them too
            names = [n for n in ("recorder", *(everyone or [s.name for s in graph.services]))
                     if n != "world_sim" and (record or n != "recorder")]
            extra.setdefault("world_sim", []).extend(["--wait-for", *names])
        self.children = [Child(s, self._argv(s, seed, extra.get(s.name, []))) for s in specs]
        if record:  # the run's metadata: how `up` was called and every service's flags
            rec = self.children[0]
            run = {"up": sys.argv, "services": {c.spec.name: c.argv[3:]
                                                for c in self.children[1:]}}
            rec.argv += ["--run", json.dumps(run)]
        self.session = None
        self.failed: str | None = None
        self._live: liveliness.Liveliness | None = None  # the run's, to see a restart back

    def _argv(self, spec: ServiceSpec, seed: int, extra: list[str]) -> list[str]:
        if spec.module:  # a user's service, named in the graph
            what = ["roboinfant.runtime.hosted", spec.name]
        else:
            what = [MAINS.get(spec.name, f"roboinfant.{spec.name}")]
        argv = [sys.executable, "-u", "-m", *what,
                "--connect", local_endpoint(self.endpoint), "--robot", self.robot]
        if self.peers:  # connected to the router, and to each other as the router tells them
            argv += ["--zenoh-mode", "peer"]
        if self.zenoh_config:
            argv += ["--zenoh-config", self.zenoh_config]
        if self.certs:
            argv += ["--certs", self.certs]
        if not self.shared_memory:
            argv += ["--no-shm"]
        return argv + service_flags(self.graph, spec, seed, extra)

    @property
    def output_lock(self):
        """The lock its output lines are written under (for others writing to ``out``)."""
        return self._lock

    def say(self, text: str) -> None:
        """One launcher line on the output."""
        with self._lock:
            print(f"[launcher] {text}", file=self.out, flush=True)

    # -- children ----------------------------------------------------------------------------
    def _popen(self, child: Child, standby: bool) -> tuple[subprocess.Popen, threading.Thread]:
        env, fds = None, ()
        if standby:  # it says "warm" on a pipe of its own when it has imported and warmed
            ready, says = os.pipe()
            os.set_blocking(ready, False)
            env, fds, child.spare_ready = {**os.environ, STANDBY: str(says)}, (says,), ready
        try:
            proc = subprocess.Popen(child.argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    stdin=subprocess.PIPE if standby else subprocess.DEVNULL,
                                    start_new_session=True, preexec_fn=_die_with_parent,
                                    text=True, bufsize=1, env=env, pass_fds=fds)
        finally:
            for fd in fds:
                os.close(fd)
        reader = threading.Thread(target=self._pump, args=(child, proc), daemon=True)
        reader.start()
        return proc, reader

    @staticmethod
    def _stop_listening(child: Child) -> None:
        """Close the pipe a child's standby says "warm" on."""
        if child.spare_ready is not None:
            os.close(child.spare_ready)
            child.spare_ready = None

    def _said_warm(self, child: Child) -> bool:
        """Whether a child's standby has said "warm" (read now if it is on the pipe)."""
        if child.spare_ready is None:
            return True
        try:
            said = os.read(child.spare_ready, 16)
        except BlockingIOError:
            return False
        self._stop_listening(child)
        return bool(said)

    def _warming(self) -> bool:
        """Whether a standby is still importing (one at a time: five at once would take the
        running loop's CPU for a second); a standby that said "warm", or closed its pipe, is
        done."""
        busy = False
        for c in self.children:
            if c.spare_ready is None:
                continue
            try:
                said = os.read(c.spare_ready, 16)
            except BlockingIOError:
                busy = True
                continue
            os.close(c.spare_ready)  # b"warm", or b"" when it exited first
            c.spare_ready = None
            if said:
                self.say(f"standby {c.spec.name} pid={c.spare.pid if c.spare else '?'} warm")
        return busy

    def _start(self, child: Child) -> None:
        if child.restarts:  # its warming standbys (others') wait until it is back
            child.restarting = time.monotonic()
        self._resume(child)
        if child.spare is not None and child.spare.poll() is None:
            # the standby takes over at once: imported and warmed already, or on its way there
            # (it runs as soon as it is warm: "go" waits on its stdin, service.wait_for_go)
            warm = self._said_warm(child)
            try:
                assert child.spare.stdin is not None
                child.spare.stdin.write("go\n")
                child.spare.stdin.flush()
            except OSError:
                self._drop_spare(child)
            else:
                child.proc, child.reader = child.spare, child.spare_reader
                child.spare = child.spare_reader = None
                self._stop_listening(child)
                child.spare_due = time.monotonic() + (self.standby_after or 0.0)
                self.say(f"started {child.spec.name} pid={child.proc.pid} (its standby"
                         + ("" if warm else ", still warming: it runs once warm") + ")")
                return
        self._drop_spare(child)
        child.proc, child.reader = self._popen(child, standby=False)
        self.say(f"started {child.spec.name} pid={child.proc.pid}")

    def _keep_spare(self, child: Child, warming: bool) -> None:
        """Start a child's standby when one is due; replace one that died later (one that
        refused its flags is not started again: its service restarts cold)."""
        if child.spare is not None:
            code = child.spare.poll()
            if code is not None:
                self._drop_spare(child)
                again = code != EXIT_CONFIG and self.standby_after is not None
                child.spare_due = (time.monotonic() + (self.standby_after or 0.0) if again
                                   else float("inf"))
                self.say(f"the standby of {child.spec.name} exited with code {code}; "
                         + ("another one follows" if again else "it restarts without one"))
            return
        if child.proc is not None and time.monotonic() >= child.spare_due and not warming:
            child.spare, child.spare_reader = self._popen(child, standby=True)
            child.spare_due = float("inf")
            self.say(f"standby {child.spec.name} pid={child.spare.pid}")

    def _back(self, child: Child) -> bool:
        """Whether a restarting child's new process has shown its liveliness token (or its
        restart is over otherwise: it died again, or RESTART_QUIET passed)."""
        if child.proc is None or child.restarting is None:
            return True
        if time.monotonic() - child.restarting > RESTART_QUIET or self._live is None:
            return True
        name = topics.STAND_INS.get(child.spec.name, child.spec.name)
        return any((liveliness.token_where(k) or ("", -1))[1] == child.proc.pid
                   for k in self._live.keys_of(name))

    def _quiet_for_restarts(self) -> bool:
        """While a service restarts, the standbys still warming are stopped (SIGSTOP) and none
        starts: a restart never shares the CPU with a standby's imports. True while one does."""
        for c in self.children:
            if c.restarting is not None and self._back(c):
                c.restarting = None
        quiet = any(c.restarting is not None for c in self.children)
        for c in self.children:
            if quiet and c.spare is not None and c.spare_ready is not None and not c.spare_paused:
                try:
                    os.kill(c.spare.pid, signal.SIGSTOP)
                    c.spare_paused = True
                    self.say(f"standby {c.spec.name} pid={c.spare.pid} paused while "
                             + ", ".join(x.spec.name for x in self.children
                                         if x.restarting is not None) + " restarts")
                except ProcessLookupError:
                    pass
            elif not quiet and c.spare_paused:
                self._resume(c)
        return quiet

    def _resume(self, child: Child) -> None:
        """Let a paused standby go on (SIGCONT)."""
        if child.spare_paused and child.spare is not None:
            try:
                os.kill(child.spare.pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
            self.say(f"standby {child.spec.name} pid={child.spare.pid} resumed")
        child.spare_paused = False

    @staticmethod
    def _dismiss(spare: subprocess.Popen) -> None:
        """Close a standby's stdin: it exits (``service.wait_for_go``)."""
        try:
            if spare.stdin is not None:
                spare.stdin.close()
        except OSError:
            pass

    def _drop_spare(self, child: Child) -> None:
        """Close a child's standby (its stdin: it exits) and wait for it."""
        self._resume(child)
        self._stop_listening(child)
        spare, child.spare = child.spare, None
        if spare is None:
            return
        self._dismiss(spare)
        try:
            spare.wait(timeout=STOP_GRACE)
        except subprocess.TimeoutExpired:
            spare.kill()
            spare.wait()
        if child.spare_reader is not None:
            child.spare_reader.join(timeout=1.0)
            child.spare_reader = None

    def _pump(self, child: Child, proc: subprocess.Popen) -> None:
        assert proc.stdout is not None
        width = max(len(c.spec.name) for c in self.children)
        for line in proc.stdout:
            with self._lock:
                print(f"[{child.spec.name:<{width}}] {line.rstrip()}", file=self.out, flush=True)

    def _watch(self) -> None:
        """Restart children that died while we were not stopping."""
        warming = self._warming()
        warming = self._quiet_for_restarts() or warming  # read every standby's pipe first
        for child in self.children:
            self._keep_spare(child, warming)
            warming = warming or child.spare_ready is not None
            proc = child.proc
            if proc is None:
                if time.monotonic() >= child.next_start and not self.stop_event.is_set():
                    self._start(child)
                continue
            code = proc.poll()
            if code is None or self.stop_event.is_set():
                continue
            proc.wait()
            if child.reader is not None:
                child.reader.join(timeout=1.0)
            child.exits.append(code)
            child.proc = None
            if code in (EXIT_REPLACED, EXIT_FINISHED, EXIT_CONFIG):
                self._drop_spare(child)  # not to be restarted: its standby is not needed
                child.spare_due = float("inf")
            if code == EXIT_REPLACED:
                child.next_start = float("inf")  # it lives elsewhere now
                self.say(f"{child.spec.name} was replaced by another instance (--replace); "
                         "not restarting it here")
                continue
            if code == EXIT_FINISHED:
                child.next_start = float("inf")
                self.say(f"{child.spec.name} finished (its source ended); not restarting it")
                continue
            if code == EXIT_DISMISSED:  # a standby that never ran: no crash, not counted
                child.next_start = time.monotonic()
                self.say(f"{child.spec.name} pid={proc.pid} exited before it ran (a standby "
                         "told to stop); starting it again at once, not counted as a restart")
                continue
            if code == EXIT_CONFIG:  # argparse's code too: the same flags would fail again
                self.failed = (f"{child.spec.name} refused its flags or files (exit code "
                               f"{code}, its line above says why); not restarting it")
                self.say(self.failed)
                self.stop_event.set()
                return
            if child.restarts >= self.max_restarts:
                self.failed = (f"{child.spec.name} exited with code {code} and was restarted "
                               f"{child.restarts} times already; giving up")
                self.say(self.failed)
                self.stop_event.set()
                return
            child.restarts += 1
            # the first restart at once; then 0.25 s, doubling to 4 s (a crash loop)
            delay = 0.0 if child.restarts == 1 else min(0.25 * 2 ** (child.restarts - 2), 4.0)
            child.next_start = time.monotonic() + delay
            self.say(f"{child.spec.name} exited with code {code}; restart "
                     f"{child.restarts}/{self.max_restarts} in {delay:.2f} s")

    def stop_children(self) -> None:
        """SIGTERM every child's process group (the recorder last, so it keeps what the others
        sent), SIGKILL what is left after the grace period."""
        deadline = time.monotonic() + STOP_GRACE
        for c in self.children:  # a standby exits when its stdin closes; SIGTERM too, below
            self._resume(c)
            if c.spare is not None:
                self._dismiss(c.spare)
        services = [c.proc for c in self.children if c.proc is not None
                    and c.spec.name != "recorder"] + [c.spare for c in self.children
                                                      if c.spare is not None]
        tools = [c.proc for c in self.children if c.proc is not None
                 and c.spec.name == "recorder"]
        self._terminate(services, deadline - 0.8 if tools else deadline)
        self._terminate(tools, deadline)
        for c in self.children:
            for reader in (c.reader, c.spare_reader):
                if reader is not None:
                    reader.join(timeout=1.0)
            c.proc = c.spare = c.reader = c.spare_reader = None
            self._stop_listening(c)

    def _terminate(self, procs: list[subprocess.Popen], deadline: float) -> None:
        for p in procs:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        for p in procs:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self.say(f"pid {p.pid} did not stop in {STOP_GRACE} s; killing it")
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait()

    # -- the run -------------------------------------------------------------------------------
    def run(self, duration: float | None = None,
            on_ready: Callable[[object], None] | None = None,
            before_stop: Callable[[], object] | None = None) -> int:
        """Run the graph until stopped or ``duration`` seconds after ready; the exit code."""
        def _stop(signum: int) -> None:
            self.say(f"signal {signum}: stopping")
            self.signalled = signum
            self.stop_event.set()
        zenoh.init_log_from_env_or("error")  # RUST_LOG shows the router's own log, denials too
        if self.router:
            cfg = bus.BusConfig(robot=self.robot, mode="router", listen=(self.endpoint,),
                                zenoh_config=self.zenoh_config, certs=self.certs,
                                identity="router", shared_memory=self.shared_memory)
        else:
            cfg = bus.BusConfig(robot=self.robot, mode="client", connect=(self.endpoint,),
                                zenoh_config=self.zenoh_config, certs=self.certs,
                                identity="launcher", shared_memory=self.shared_memory)
        where = f" on host {self.host}" if self.host else ""
        stop_signals = StopSignals(_stop).start()  # closed by the finally below
        try:
            deadline = time.monotonic() + (0 if self.router else self.ready_timeout)
            while True:  # a host may come up before the router's host: keep knocking
                try:
                    self.session = bus.open_session(cfg)
                    break
                except ConnectionError as exc:
                    if time.monotonic() < deadline and not self.stop_event.wait(0.5):
                        continue
                    self.say(f"cannot start the embedded router on {self.endpoint}: {exc}"
                             if self.router else f"cannot join the router: {exc}")
                    return 1
            self.say(f"{'router listening on' if self.router else 'joined the router at'} "
                     f"{self.endpoint}{where}; graph {self.graph.name} ({self.graph.clock})")
            return self._run(duration, on_ready)
        finally:
            self.stop_event.set()
            if before_stop is not None:
                before_stop()
            self.stop_children()
            if self.session is not None:
                self.session.close()
            # what a killed child held in /dev/shm (zenoh frees it only when the next process
            # on this host starts its shared memory)
            swept = shm.sweep()
            if swept:
                self.say(f"freed {len(swept)} shared-memory segments its processes left")
            stop_signals.close()

    def _run(self, duration: float | None, on_ready: Callable[[object], None] | None) -> int:
        live = self._live = liveliness.Liveliness(self.session, self.robot)
        try:
            names = [topics.STAND_INS.get(c.spec.name, c.spec.name) for c in self.children]
            for c in self.children:
                self._start(c)
            deadline = time.monotonic() + self.ready_timeout
            while not self.stop_event.is_set():
                missing = live.wait(names, timeout=0.1)
                if not missing:
                    break
                self._watch()
                if time.monotonic() > deadline:
                    self.say(f"not alive after {self.ready_timeout:.0f} s: "
                             f"{', '.join(sorted(missing))}")
                    return 1
            else:
                return 0 if self.failed is None else 1
            self.say(f"ready: {len(names)} services alive ({', '.join(names)})")
            if self.standby_after is not None:  # not the recorder's: it would record at once
                for c in self.children:
                    if c.spec.name != "recorder":
                        c.spare_due = time.monotonic() + self.standby_after
            if on_ready is not None:
                on_ready(self.session)
            end = time.monotonic() + duration if duration else None
            while not self.stop_event.wait(0.05):
                self._watch()
                if end is not None and time.monotonic() >= end:
                    self.say(f"duration of {duration:g} s reached: stopping")
                    break
            return 0 if self.failed is None else 1
        finally:
            live.close()
