"""A graph file run in one process: each service's own ``setup`` on a node of a local bus, in
the graph's order, with the flags ``up`` would give it. Messages go through the wire format to
every subscriber in the order they were published; a step's questions (sim/reset) wait their
turn in the same queue and are answered by world_sim's own handler. Lockstep only: the bus is
deterministic there, so a graph run here gives the episodes the processes give (the same code
on both, not a copy of it); ``tests/unit/lab/test_local_bus.py`` shows it.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import io
import logging
import threading
import time
from collections.abc import Callable, Sequence
from typing import Any

from roboinfant.messages import msgs, topics
from roboinfant.runtime import asking, bus, config, user_services
from roboinfant.runtime.join import Join, subscribe_joined
from roboinfant.runtime.liveliness import AllAlive
from roboinfant.runtime.service import parser_for
from roboinfant.runtime.step import run_step
from roboinfant.tools.graph import Graph
from roboinfant.tools.launcher import service_flags

TICK = 0.05  # s between ticks while nothing is in flight (a node's spin period)


def entries() -> dict[str, tuple[type, Callable]]:
    """Each service's config class and setup, by name."""
    from roboinfant.arbiter.core import ArbiterConfig
    from roboinfant.arbiter.node import setup as arbiter
    from roboinfant.learner.node import setup as learner
    from roboinfant.learner.settings import LearnerConfig
    from roboinfant.motor.core import MotorConfig
    from roboinfant.motor.node import setup as motor
    from roboinfant.tracker.core import TrackerConfig
    from roboinfant.tracker.node import setup as tracker
    from roboinfant.world_sim.node import setup as world_sim
    from roboinfant.world_sim.settings import WorldSimConfig
    own: dict[str, tuple[type, Callable]] = {
        "world_sim": (WorldSimConfig, world_sim), "tracker": (TrackerConfig, tracker),
        "learner": (LearnerConfig, learner), "arbiter": (ArbiterConfig, arbiter),
        "motor": (MotorConfig, motor)}
    for name, added in user_services.ADDED.items():  # a graph's users' services: their steps
        own[name] = (added.config, _hosted(added.step))
    return own


def _hosted(step_cls: type) -> Callable:
    """The setup of a user's step: the step on the node, as ``hosted`` puts it on a bus."""
    def setup(node: Any, cfg: Any) -> Callable[[], None] | None:
        return run_step(node, step_cls(cfg))
    return setup


class LocalPublisher:
    """Puts a service's messages, stamped and encoded, in the bus's queue."""

    def __init__(self, node: LocalNode, stream: topics.Stream) -> None:
        self.node, self.stream, self.seq = node, stream, 0

    def put(self, msg: msgs.Message) -> None:
        """Queue ``msg`` for the stream's subscribers; TypeError for another stream's type."""
        if not isinstance(msg, self.stream.msg):
            raise TypeError(f"{self.stream.name} carries {self.stream.msg.TYPE}, not {msg.TYPE}")
        data = msgs.encode(msg, seq=self.seq)
        self.seq += 1
        self.node.published[self.stream.name] += 1
        self.node.bus.queue.append(("msg", self.stream.name, data))


class LocalNode:
    """The ``Node`` interface a service's ``setup`` uses, on the local bus."""

    def __init__(self, local: LocalBus, service: str) -> None:
        self.bus, self.service, self.robot = local, service, local.robot
        self.log = logging.getLogger(f"roboinfant.local.{service}")
        self.bad_log = bus.RateLimitedLog(self.log)
        self.received: collections.Counter[str] = collections.Counter()
        self.published: collections.Counter[str] = collections.Counter()
        self.rejected: collections.Counter[str] = collections.Counter()
        self.sim_time = 0.0
        self.stop_event = threading.Event()
        self.finished = False
        self._on_close: list[Callable[[], None]] = []

    def publisher(self, stream: str) -> LocalPublisher:
        """A publisher on the local bus."""
        return LocalPublisher(self, topics.lookup(stream))

    def subscribe(self, stream: str, handler: Callable[[Any], None]) -> None:
        """Hand each of the stream's messages to ``handler`` (through ``bus.deliver``)."""
        self.bus.subs[stream].append((self, topics.lookup(stream).msg, handler))

    def join(self, streams: Sequence[str], handler: Callable[[dict[str, msgs.Message]], None],
             window: int = 64) -> Join:
        """As ``bus.Node.join``."""
        return subscribe_joined(self, streams, handler, window)

    def queryable(self, name: str, handler: Callable[[bytes], bytes]) -> None:
        """Answer the bus's questions to ``name``."""
        self.bus.queries[name] = (self, handler)

    def asker(self) -> asking.Asker:
        """A step's questions, queued behind what is already in flight."""
        return lambda name, msg: self.bus.queue.append(("ask", self, name, msg))

    def locked(self, fn: Callable[[], None]) -> None:
        """One thread delivers everything: run ``fn()``."""
        fn()

    def watch_liveliness(self) -> AllAlive:
        """Every service is alive."""
        return AllAlive()

    def on_close(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` at close."""
        self._on_close.append(fn)

    def close(self) -> None:
        """Stop, and run what the service asked to run at close."""
        self.stop_event.set()
        for fn in reversed(self._on_close):
            fn()
        self._on_close.clear()


class LocalBus:
    """The services of a lockstep graph in one process; ``log``: their lines, each prefixed
    with its service, as ``up`` prints them."""

    def __init__(self, graph: Graph, seed: int = 0, extra: dict[str, list[str]] | None = None,
                 log: io.TextIOBase | None = None, robot: str = topics.DEFAULT_ROBOT) -> None:
        if graph.clock != "lockstep":
            raise ValueError(f"{graph.path}: runs on the {graph.clock} clock; one process runs "
                             "lockstep graphs only")
        known = entries()
        for spec in graph.services:
            if spec.name not in known:
                raise ValueError(f"{graph.path}: {spec.name} does not run in one process "
                                 f"(only {', '.join(known)} do)")
        self.robot = robot
        self.queue: collections.deque = collections.deque()
        self.subs: dict[str, list] = collections.defaultdict(list)
        self.queries: dict[str, tuple[LocalNode, Callable[[bytes], bytes]]] = {}
        self.watchers: dict[str, list[Callable[[msgs.Message], None]]] = (
            collections.defaultdict(list))
        self.nodes: list[LocalNode] = []
        self.ticks: list[Callable[[], None]] = []
        self.log = log or io.StringIO()
        try:
            for spec in graph.services:
                cfg_cls, setup = known[spec.name]
                flags = service_flags(graph, spec, seed, (extra or {}).get(spec.name, []))
                cfg = config.from_args(cfg_cls, _parse(spec.name, cfg_cls, flags))
                node = LocalNode(self, spec.name)
                self._handler_for(node)
                self.nodes.append(node)
                tick = setup(node, cfg)
                if tick is not None:
                    self.ticks.append(tick)
        except BaseException:
            self.close()
            raise

    def _handler_for(self, node: LocalNode) -> None:
        h = logging.StreamHandler(self.log)
        h.setFormatter(logging.Formatter(f"[{node.service:<9}] %(levelname).1s %(message)s"))
        node.log.handlers[:] = [h]
        node.log.propagate = False
        node.log.setLevel(logging.INFO)

    def __enter__(self) -> LocalBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close every node, last first (a learner's --save writes its file)."""
        for node in reversed(self.nodes):
            node.close()
            node.log.handlers.clear()  # the log stream may close after the run
        self.nodes.clear()

    def watch(self, stream: str, fn: Callable[[msgs.Message], None]) -> None:
        """Call ``fn`` with each message on ``stream``, decoded (as ``bus.watch`` does)."""
        self.watchers[stream].append(fn)

    def keep(self, *streams: str) -> dict[str, list[msgs.Message]]:
        """Every message from now on on each of ``streams``, in lists that fill as it runs."""
        kept: dict[str, list[msgs.Message]] = {s: [] for s in streams}
        for stream, got in kept.items():
            self.watch(stream, got.append)
        return kept

    def pump(self, until: Callable[[], bool] = lambda: False) -> int:
        """Deliver what is in flight, and what that publishes, until nothing is or ``until()``
        (lockstep's loop feeds itself: a frame's command brings the next frame); how many."""
        n = 0
        while self.queue and not until():
            item = self.queue.popleft()
            n += 1
            if item[0] == "ask":
                self._answer(*item[1:])
                continue
            _, stream, data = item
            for node, cls, handler in self.subs.get(stream, ()):
                bus.deliver(node, stream, cls, handler, data)
            watchers = self.watchers.get(stream, ())
            if watchers:
                try:
                    msg = msgs.decode(data, topics.lookup(stream).msg)
                except msgs.MessageError:
                    continue  # a watcher sees what decodes, as bus.watch does
                for fn in watchers:
                    fn(msg)
        return n

    def _answer(self, asker: LocalNode, name: str, msg: msgs.Message) -> None:
        owner = self.queries.get(name)
        if owner is None:
            asker.log.warning("%s: no service answers it in this graph", name)
            return
        node, handler = owner
        try:
            reply: bytes | None = handler(msgs.encode(msg))
        except Exception as exc:  # as the bus's queryable: the asker hears an error reply
            node.bad_log.warning("query:" + name, f"query {name} failed: {exc}")
            reply = None
        asking.warn_refused(asker.log, name, reply, msg)

    def run(self, until: Callable[[], bool], timeout: float) -> None:
        """Deliver and tick until ``until()``; RuntimeError after ``timeout`` s without it."""
        deadline = time.monotonic() + timeout
        while True:
            self.pump(lambda: until() or time.monotonic() > deadline)
            if until():
                return
            for tick in self.ticks:
                tick()
            if time.monotonic() > deadline:
                raise RuntimeError(f"the run in one process did not finish in {timeout:.0f} s")
            if not self.queue:
                time.sleep(TICK)  # nothing in flight: the ticks' period, as a node spins


def _parse(service: str, cfg_cls: type, flags: list[str]) -> argparse.Namespace:
    """The service's flags parsed as its process would; ValueError naming a bad one."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        try:
            return parser_for(service, cfg_cls).parse_args(flags)
        except SystemExit:
            pass
    lines = err.getvalue().strip().splitlines()
    raise ValueError(f"{service}: {lines[-1] if lines else 'bad flags'} ({' '.join(flags)})")
