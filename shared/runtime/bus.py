"""The Zenoh bus: session configuration, typed publish/subscribe/queryable, liveliness, health.

A ``Node`` owns one zenoh session. Zenoh delivers samples on its own threads; the node decodes
and handles each one right there, under one lock shared with ``spin``'s ticks and with queries,
so a service's core is never entered concurrently and no thread hand-off is paid per message.
A bad message is counted on the health stream, logged at most once every few seconds per
stream, and dropped: it never stops the service. The node is put together from small parts:
``liveliness`` (who is alive, and which session speaks for which service), ``parking``
(messages waiting for their sender's token), ``dedupe`` (one copy of each), ``join`` (the one
join by frame a service may need) and ``deliver`` (decode, count, handle).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import re
import socket
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import zenoh

from roboinfant.messages import msgs, topics
from roboinfant.runtime import asking, claim, heap
from roboinfant.runtime.dedupe import SequenceCheck
from roboinfant.runtime.join import Join, subscribe_joined
from roboinfant.runtime.liveliness import Liveliness
from roboinfant.runtime.node_protocol import Counted
from roboinfant.runtime.parking import Parking
from roboinfant.runtime.signals import StopSignals

log = logging.getLogger("roboinfant.runtime.bus")
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"


@dataclasses.dataclass
class BusConfig:
    """How a process joins the bus (flags spelled as zenoh's own tools spell them)."""

    robot: str = topics.DEFAULT_ROBOT
    mode: str = "client"
    connect: tuple[str, ...] = ()
    listen: tuple[str, ...] = ()
    zenoh_config: str | None = None
    multicast: bool = False
    certs: str | None = None  # certificate directory: mutual TLS (and ACL at the router)
    identity: str = ""  # whose certificate (a service's name, router, or a tool's)
    # large payloads through shared memory on one host (``shm``): off with --no-shm, with a
    # zenoh config file whose transport/shared_memory/enabled is false, or where /dev/shm
    # cannot hold a pool
    shared_memory: bool = True

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.mode not in ("client", "peer", "router"):
            raise ValueError(f"--zenoh-mode must be client, peer or router, not {self.mode!r}")
        for ep in (*self.connect, *self.listen):
            if "/" not in ep:
                raise ValueError(f"endpoint {ep!r} is not of the form tcp/HOST:PORT")
            if self.certs and not ep.startswith("tls/"):
                raise ValueError(f"endpoint {ep!r}: with certificates (--certs) the bus runs "
                                 "on tls/HOST:PORT endpoints")
            if not self.certs and ep.startswith("tls/"):
                raise ValueError(f"endpoint {ep!r} is TLS: give the certificate directory "
                                 "(--certs DIR)")
        if self.zenoh_config and not os.path.isfile(self.zenoh_config):
            raise ValueError(f"zenoh config file {self.zenoh_config!r} does not exist")
        if self.zenoh_config:
            read_config_file(self.zenoh_config)
        if self.certs:
            from roboinfant.runtime import security
            security.check_certs(self.certs, self.identity or "observer")


def add_bus_arguments(parser: argparse.ArgumentParser) -> None:
    """Add --robot, --zenoh-mode, --connect, --listen, --zenoh-config, --multicast."""
    g = parser.add_argument_group("bus")
    g.add_argument("--robot", default=topics.DEFAULT_ROBOT, help="robot name in key expressions")
    g.add_argument("--zenoh-mode", dest="zenoh_mode", default=None,
                   choices=("client", "peer", "router"),
                   help="zenoh mode (default: client if --connect is given or no --listen)")
    g.add_argument("-e", "--connect", action="append", default=[],
                   help=f"endpoint to connect to (default {DEFAULT_ENDPOINT})")
    g.add_argument("-l", "--listen", action="append", default=[], help="endpoint to listen on")
    g.add_argument("-c", "--zenoh-config", default=None,
                   help="zenoh JSON5 config file (default: $ZENOH_CONFIG if set)")
    g.add_argument("--multicast", action="store_true", help="enable multicast scouting")
    g.add_argument("--no-shm", dest="no_shm", action="store_true",
                   help="send large messages over the network, not through shared memory "
                        "(default: through /dev/shm on one host)")
    g.add_argument("--certs", default=None, metavar="DIR",
                   help="certificate directory (roboinfant certs): mutual TLS on tls/ "
                        "endpoints (default: $ROBOINFANT_CERTS if set)")


def bus_config_from_args(args: argparse.Namespace, identity: str = "") -> BusConfig:
    """BusConfig from parsed flags and the ZENOH_CONFIG variable; ``identity``: whose
    certificate a secured bus uses (a service's name; tools name theirs)."""
    mode = args.zenoh_mode or ("peer" if args.listen and not args.connect else "client")
    connect = tuple(args.connect)
    zconf = args.zenoh_config or os.environ.get("ZENOH_CONFIG") or None
    if mode == "client" and not connect and not zconf:
        connect = (DEFAULT_ENDPOINT,)
    certs = getattr(args, "certs", None) or os.environ.get("ROBOINFANT_CERTS") or None
    if certs and mode == "client" and connect == (DEFAULT_ENDPOINT,):
        connect = ("tls/" + DEFAULT_ENDPOINT.split("/", 1)[1],)
    cfg = BusConfig(robot=args.robot, mode=mode, connect=connect, listen=tuple(args.listen),
                    zenoh_config=zconf, multicast=args.multicast, certs=certs,
                    identity=identity, shared_memory=not getattr(args, "no_shm", False))
    cfg.validate()
    return cfg


def config_settings(cfg: BusConfig) -> list[tuple[str, Any]]:
    """The (path, value) settings a BusConfig puts over zenoh's config (file or defaults)."""
    out: list[tuple[str, Any]] = [("mode", cfg.mode)]
    if cfg.connect:
        out.append(("connect/endpoints", list(cfg.connect)))
    if cfg.listen:
        out.append(("listen/endpoints", list(cfg.listen)))
    elif cfg.mode == "peer" and not cfg.zenoh_config:
        out.append(("listen/endpoints", ["tcp/127.0.0.1:0"]))
    if not cfg.multicast:
        out.append(("scouting/multicast/enabled", False))
    if not cfg.shared_memory:
        out.append(("transport/shared_memory/enabled", False))
    else:  # the node's own pool carries large payloads (``shm``), not a second one of zenoh's
        out.append(("transport/shared_memory/transport_optimization/enabled", False))
    if cfg.certs:
        from roboinfant.runtime import security
        ident = cfg.identity or "observer"
        out.append(("transport/link/tls",
                    security.tls_settings(cfg.certs, ident, listening=cfg.mode != "client")))
        if cfg.mode == "router":
            out.append(("access_control", security.access_control()))
    return out


def config_dict(cfg: BusConfig) -> dict:
    """The settings as one nested dict (a config file zenohd reads)."""
    root: dict = {}
    for path, value in config_settings(cfg):
        *parents, leaf = path.split("/")
        node = root
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return root


def read_config_file(path: str) -> zenoh.Config:
    """A zenoh (zenohd) JSON5 config file; ValueError in one line naming the file and where
    it does not parse (zenoh's own text spans lines and ends in its Rust source path)."""
    try:
        return zenoh.Config.from_file(path)
    except zenoh.ZError as exc:
        text = re.sub(r"\s+at /\S+\.rs:\d+\.?", "", str(exc))
        where = re.search(r"-->\s*(\d+):(\d+)", text)
        what = re.search(r"=\s*(.+)", text)
        if where and what:
            text = f"line {where.group(1)}, column {where.group(2)}: {what.group(1).strip()}"
        raise ValueError(f"zenoh config file {path}: {' '.join(text.split())}") from None


def zenoh_config(cfg: BusConfig) -> zenoh.Config:
    """A zenoh.Config for a BusConfig; flags override the file's settings."""
    conf = read_config_file(cfg.zenoh_config) if cfg.zenoh_config else zenoh.Config()
    for path, value in config_settings(cfg):
        conf.insert_json5(path, json.dumps(value))
    return conf


def shared_memory_wanted(cfg: BusConfig) -> bool:
    """Whether ``cfg`` asks for shared memory: not turned off by --no-shm nor by its zenoh
    config file (``transport/shared_memory/enabled: false``)."""
    if not cfg.shared_memory:
        return False
    if cfg.zenoh_config:
        try:
            on = read_config_file(cfg.zenoh_config).get_json("transport/shared_memory/enabled")
        except (ValueError, zenoh.ZError):
            return True  # validate() names what is wrong with the file
        return json.loads(on) is not False
    return True


def open_pool(cfg: BusConfig, warn: Callable[[str], None]) -> tuple[BusConfig, Any]:
    """``cfg`` and its sender's shared-memory pool (``shm.SharedPool``; None: the network
    way). Where the pool cannot be had (``/dev/shm`` missing or too small) ``warn`` gets one
    line and the session is opened without shared memory."""
    from roboinfant.runtime import shm
    pool, problem = shm.open_pool(shared_memory_wanted(cfg))
    if problem is not None:
        warn(f"shared memory off: {problem}; large messages go over the network")
    if pool is None and cfg.shared_memory:
        cfg = dataclasses.replace(cfg, shared_memory=False)
    return cfg, pool


def open_session(cfg: BusConfig) -> zenoh.Session:
    """Open a zenoh session; raise ConnectionError with the endpoints on failure."""
    try:
        return zenoh.open(zenoh_config(cfg))
    except zenoh.ZError as exc:
        raise ConnectionError(session_error(cfg, str(exc))) from None


def drain(session: zenoh.Session, robot: str = topics.DEFAULT_ROBOT,
          timeout: float = 30.0) -> bool:
    """Wait until the router (or the peers) has taken every put this session made so far.

    A liveliness query travels the same link behind the puts and is answered only after the
    other end has routed them, so closing the session afterwards loses nothing that is still in
    its own send queue. False when no answer came within ``timeout`` (the far end is stuck)."""
    try:
        replies = session.liveliness().get(topics.liveliness_key("**", robot),
                                           timeout=timeout)
        t0 = time.monotonic()
        for _ in replies:
            pass
        return time.monotonic() - t0 < timeout
    except zenoh.ZError:
        return False


def watch(session: zenoh.Session, stream: str, fn: Callable[[Any], None],
          robot: str = topics.DEFAULT_ROBOT) -> Any:
    """A tool's subscriber on a plain session: each message of ``stream`` of ``robot``,
    decoded as the stream's type, to ``fn``; one that does not decode is skipped. Undeclare
    it when done."""
    cls = topics.lookup(stream).msg

    def on_sample(sample: zenoh.Sample) -> None:
        try:
            msg = msgs.decode(sample.payload.to_bytes(), cls)
        except msgs.MessageError:
            return
        fn(msg)
    return session.declare_subscriber(topics.key(stream, robot), on_sample)


def session_error(cfg: BusConfig, text: str) -> str:
    """One line a user can act on, from zenoh's error text (its Rust source path dropped)."""
    text = " ".join(re.sub(r"\s+at /\S+\.rs:\d+\.?", "", text).split())
    if "Unable to connect" in text and cfg.connect:
        return (f"no router at {', '.join(cfg.connect)}: is `roboinfant up` running there? "
                "(or pass --connect ENDPOINT)")
    if "in use" in text.lower() and cfg.listen:
        return (f"cannot listen on {', '.join(cfg.listen)}: the address is in use (another "
                "`roboinfant up`?); choose another with --listen tcp/127.0.0.1:PORT")
    where = ", ".join(cfg.connect or cfg.listen) or "(config file)"
    return f"cannot open zenoh session ({cfg.mode}, {where}): {text}"


class RateLimitedLog:
    """Logs a key at most once per ``period`` seconds, saying how many were suppressed."""

    def __init__(self, logger: logging.Logger, period: float = 5.0) -> None:
        self.logger, self.period = logger, period
        self._last: dict[str, float] = {}
        self._suppressed: Counter[str] = Counter()

    def warning(self, key: str, text: str) -> None:
        """Log ``text`` unless ``key`` was logged less than ``period`` ago."""
        now = time.monotonic()
        if now - self._last.get(key, -1e9) < self.period:
            self._suppressed[key] += 1
            return
        n = self._suppressed.pop(key, 0)
        self._last[key] = now
        self.logger.warning("%s%s", text, f" (+{n} similar suppressed)" if n else "")


class Publisher:
    """Typed publisher of one stream; stamps ``seq`` and counts what it sends."""

    def __init__(self, node: Node, stream: topics.Stream) -> None:
        self.node, self.stream = node, stream
        cc = (zenoh.CongestionControl.BLOCK if stream.kind == "data"
              else zenoh.CongestionControl.DROP)
        self._pub = node.session.declare_publisher(topics.key(stream.name, node.robot),
                                                   congestion_control=cc)
        self._id = self._pub.id  # what its messages' source info names
        self._pool = node.pool
        self.seq = 0

    def put(self, msg: msgs.Message) -> msgs.Message:
        """Publish a message, its ``seq`` on the wire replaced by this publisher's counter."""
        if not isinstance(msg, self.stream.msg):
            raise TypeError(f"{self.stream.name} carries {self.stream.msg.TYPE}, not {msg.TYPE}")
        data = msgs.encode(msg, seq=self.seq)
        self._pub.put(data if self._pool is None else self._pool.payload(data),
                      source_info=zenoh.SourceInfo(self._id, self.seq & 0xFFFFFFFF))
        self.seq += 1
        self.node.published[self.stream.name] += 1
        return msg


Handler = Callable[[Any], None]


class Node:
    """One service on the bus: session, subscriptions handled on one thread, token, health."""

    CLOSE_WAIT = 2.0  # seconds close waits for a handler that is running
    RELEASE_WAIT = 0.5  # seconds close waits for subscribers to let go of its buffers

    def __init__(self, service: str, cfg: BusConfig, health_period: float = 1.0) -> None:
        self.service, self.cfg, self.robot = service, cfg, cfg.robot
        self.health_period = health_period
        self.log = logging.getLogger(f"roboinfant.{service}")
        self.bad_log = RateLimitedLog(self.log)
        self.received: Counter[str] = Counter()
        self.published: Counter[str] = Counter()
        self.rejected: Counter[str] = Counter()
        self.shared: Counter[str] = Counter()  # of received: those that came in shared memory
        self.sim_time = 0.0
        self.stop_event = threading.Event()
        self._lock = threading.RLock()
        self._handlers: dict[str, tuple[type[msgs.Message], Handler]] = {}
        self._entities: list[Any] = []
        self._started = time.monotonic()
        self.session: zenoh.Session | None = None
        self.pool: Any = None  # its shared-memory pool (``shm.SharedPool``), once open
        self.where = (socket.gethostname(), os.getpid())  # this instance, in its token
        self.replaced = False  # stopped because another instance took over
        self.finished = False  # stopped because its work is done (service.EXIT_FINISHED)
        self._health_thread: threading.Thread | None = None
        self._on_close: list[Callable[[], None]] = []
        # messages from a session whose token has not been heard yet
        self._parked = Parking(self._dispatch, self._reject_foreign, self.PARK_SECONDS)
        self._sequence = SequenceCheck()  # (session, publisher) -> its last seq
        self._signals: StopSignals | None = None

    def on_close(self, fn: Callable[[], None]) -> None:
        """Run ``fn`` when the node closes, before its session does."""
        self._on_close.append(fn)

    # -- lifecycle -------------------------------------------------------------------------
    def __enter__(self) -> Node:
        if not self.cfg.identity:  # on a secured bus a service shows its own certificate
            self.cfg = dataclasses.replace(self.cfg, identity=self.service)
        self.cfg, self.pool = open_pool(self.cfg, self.log.warning)
        heap.keep_large_buffers()  # a large message's buffers from the heap (``heap``)
        self.session = open_session(self.cfg)
        self.zid = str(self.session.zid())
        self._live = Liveliness(self.session, self.robot)
        self._live.on_token(self._release)
        self.on_close(self._live.close)
        self._health_pub = Publisher(self, topics.lookup(f"{self.service}/health"))
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Stop health, undeclare everything, close the session (idempotent)."""
        self.stop_event.set()
        if self._health_thread is not None:
            self._health_thread.join(timeout=2.0)
            self._health_thread = None
        for fn in self._on_close:
            fn()
        self._on_close.clear()
        # a handler running now finishes first (up to CLOSE_WAIT: one blocked on a cut link must
        # not keep the node from closing); later ones see the stop and return
        if self._lock.acquire(timeout=self.CLOSE_WAIT):
            self._lock.release()
        if self.pool is not None and self.pool.sent:
            # what it sent last may still wait in a subscriber's queue: its buffers die with
            # this process (up to RELEASE_WAIT: a reader that was killed holds on until
            # zenoh's watchdog lets go, and `up` gives a service 2.5 s to stop)
            self.pool.released(self.RELEASE_WAIT)
        if self.session is not None:
            for ent in reversed(self._entities):
                try:
                    ent.undeclare()
                except Exception:  # already gone with the session
                    pass
            self._entities.clear()
            self.session.close()
            self.session = None
        self.pool = None
        if self._signals is not None:
            self._signals.close()
            self._signals = None

    def install_signal_handlers(self) -> None:
        """SIGINT/SIGTERM stop ``spin`` so the session is closed on the way out (the handlers
        are put back once the node has closed)."""
        def _stop(signum: int) -> None:
            self.log.info("signal %d: stopping", signum)
            self.stop_event.set()
        if self._signals is None:
            self._signals = StopSignals(_stop).start()

    def others(self) -> list[tuple[str, int]]:
        """(host, pid) of every other live instance of this service (``claim.others``)."""
        return claim.others(self)

    def claim(self, replace: bool = False, grace: float = 3.0) -> None:
        """One service of a robot lives once on the bus (``claim.claim``); call before
        declaring anything."""
        claim.claim(self, replace, grace)

    def announce(self) -> None:
        """Declare the liveliness token (it says host, pid and session) and the stop queryable,
        and start health; call after all declarations."""
        assert self.session is not None

        def on_stop(query: zenoh.Query) -> None:
            self.log.warning("replaced by another %s: stopping", self.service)
            self.replaced = True
            self.stop_event.set()
            query.reply(query.key_expr, b'{"ok": true}')

        self._entities.append(self.session.declare_queryable(
            topics.stop_key(self.service, self.robot, self.where), on_stop))
        self._entities.append(self.session.liveliness().declare_token(
            topics.liveliness_key(self.service, self.robot, self.where) + f"/{self.zid}"))
        self._health_thread = threading.Thread(target=self._health_loop, daemon=True,
                                               name=f"{self.service}-health")
        self._health_thread.start()

    # -- declarations ----------------------------------------------------------------------
    def publisher(self, stream: str) -> Publisher:
        """A typed publisher for a stream of the table."""
        return Publisher(self, topics.lookup(stream))

    def subscribe(self, stream: str, handler: Handler) -> None:
        """Call ``handler(msg)`` on the spin thread for each valid message of ``stream``."""
        assert self.session is not None
        row = topics.lookup(stream)
        self._handlers[stream] = (row.msg, handler)
        # what every sample touches, bound once: this runs once per message, on a thread that
        # has just woken, so each look-up saved is one less cache miss (see README, speed)
        lock, stop, live, shared = self._lock, self.stop_event, self._live, self.shared

        def _on_sample(sample: zenoh.Sample, _s: str = stream, _by: str = row.publisher,
                       _cls: type[msgs.Message] = row.msg, _h: Handler = handler) -> None:
            src = sample.source_info
            if src is None:
                self._reject_foreign(_s, _by, "unknown")
                return
            sid = src.source_id
            zid, sn = str(sid.zid), src.source_sn
            with lock:
                if stop.is_set():  # closing: its publishers are being undeclared
                    return
                if self._repeated((zid, sid.eid), sn, _s):
                    return
                if sample.payload.as_shm() is not None:
                    shared[_s] += 1
                if ((self._parked and self._waits(zid, _by))
                        or not live.speaks_for(_by, zid)):
                    self._park(zid, _s, sample.payload.to_bytes())
                    return
                deliver(self, _s, _cls, _h, sample.payload.to_bytes())

        self._entities.append(self.session.declare_subscriber(
            topics.key(stream, self.robot), _on_sample))

    def _repeated(self, publisher: tuple[str, int], sn: int, stream: str) -> bool:
        """True (counted, logged) for a message whose publisher sent a later one already, or
        this one (``dedupe.SequenceCheck``)."""
        last = self._sequence.repeated(publisher, sn)
        if last is None:
            return False
        self.received[stream] += 1
        self.rejected[stream] += 1
        self.bad_log.warning("repeated:" + stream, f"dropped a message on {stream}: its "
                             f"publisher's message {last} came already (this is {sn})")
        return True

    PARK_SECONDS = 1.0  # how long a message waits for its sender's token

    def _park(self, zid: str, stream: str, data: bytes) -> None:
        """Hold a message until its sender's token is heard (``parking.Parking``)."""
        self._parked.park(zid, stream, data, time.monotonic(), self._live.speaks_for)

    def _waits(self, zid: str, service: str) -> bool:
        """True when a message of ``service`` from session ``zid`` is parked."""
        return self._parked.waits(zid, service)

    def _expire(self, now: float) -> None:
        """Hand on or reject what waited longer than PARK_SECONDS (call under the lock)."""
        self._parked.expire(now, self._live.speaks_for)

    def _release(self, service: str, zid: str) -> None:
        """A token was heard: hand on, in order, what its session sent for its streams."""
        with self._lock:
            self._parked.release(service, zid)

    def _reject_foreign(self, stream: str, publisher: str, zid: str) -> None:
        with self._lock:
            self.received[stream] += 1
            self.rejected[stream] += 1
        self.bad_log.warning("foreign:" + stream, f"rejected a message on {stream}: not from "
                             f"the robot's {publisher} (source {zid})")

    def subscribe_raw(self, key_expr: str, handler: Callable[[str, bytes], None]) -> None:
        """Call ``handler(key, bytes)`` (under the node lock) for every sample on ``key_expr``
        (those that came in shared memory counted in ``shared``, by stream)."""
        assert self.session is not None

        def _on_sample(sample: zenoh.Sample) -> None:
            with self._lock:
                if not self.stop_event.is_set():  # as _dispatch: none once closing
                    key = str(sample.key_expr)
                    if sample.payload.as_shm() is not None:
                        self.shared[topics.stream_of(key, self.robot) or key] += 1
                    handler(key, sample.payload.to_bytes())

        self._entities.append(self.session.declare_subscriber(key_expr, _on_sample))

    def join(self, streams: Sequence[str], handler: Callable[[dict[str, msgs.Message]], None],
             window: int = 64) -> Join:
        """Call ``handler({stream: msg})`` once each of ``streams`` has delivered its message
        for a frame (by frame_seq), on the spin thread as ``subscribe`` does (``join.Join``)."""
        return subscribe_joined(self, streams, handler, window)

    def request(self, name: str, payload: bytes, timeout: float = 5.0) -> list[bytes | None]:
        """Ask this robot's queryable ``name``; each reply's bytes (None: an error reply).
        Blocks: call it from a worker thread, never from a handler."""
        assert self.session is not None
        return [None if r.ok is None else r.ok.payload.to_bytes()
                for r in self.session.get(topics.key(name, self.robot), payload=payload,
                                          timeout=timeout)]

    def asker(self) -> asking.Asker:
        """``ask(name, msg)``: a step's question, asked from a worker thread (``request``)."""
        return asking.threaded(self)

    def queryable(self, name: str, handler: Callable[[bytes], bytes]) -> None:
        """Answer queries on ``name`` with ``handler(payload) -> reply bytes``."""
        assert self.session is not None

        def _on_query(query: zenoh.Query) -> None:
            payload = query.payload.to_bytes() if query.payload is not None else b""
            with self._lock:
                try:
                    reply = handler(payload)
                except Exception as exc:
                    self.bad_log.warning("query:" + name, f"query {name} failed: {exc}")
                    reply = json.dumps({"ok": False, "error": str(exc)}).encode()
            query.reply(query.key_expr, reply)

        self._entities.append(self.session.declare_queryable(topics.key(name, self.robot),
                                                             _on_query))

    def locked(self, fn) -> None:
        """Run ``fn()`` under the node's lock, as the handlers run (from other threads)."""
        with self._lock:
            fn()

    def watch_liveliness(self) -> Liveliness:
        """The node's liveliness watcher on this robot's services (closed with the node)."""
        assert self.session is not None
        return self._live

    # -- running ---------------------------------------------------------------------------
    def _dispatch(self, stream: str, data: bytes) -> None:
        """Hand on a message that waited for its sender's token."""
        cls, handler = self._handlers[stream]
        with self._lock:
            if not self.stop_event.is_set():  # closing: its publishers are being undeclared
                deliver(self, stream, cls, handler, data)

    def spin(self, tick: Callable[[], None] | None = None, tick_period: float = 0.05) -> None:
        """Serve until stopped; call ``tick()`` (under the handler lock) every ``tick_period``."""
        while not self.stop_event.wait(tick_period if tick is not None else 0.2):
            if tick is not None:
                with self._lock:
                    tick()

    def health(self) -> msgs.Health:
        """The current health message (counters so far)."""
        return msgs.Health(t=self.sim_time, seq=0, frame_seq=-1, service=self.service,
                           pid=os.getpid(), uptime=time.monotonic() - self._started,
                           received=dict(self.received), published=dict(self.published),
                           rejected=dict(self.rejected), shared=dict(self.shared))

    def _health_loop(self) -> None:
        while not self.stop_event.wait(self.health_period):
            with self._lock:
                self._expire(time.monotonic())
            try:
                self._health_pub.put(self.health())
            except Exception as exc:  # session closing under us
                self.log.debug("health publish failed: %s", exc)
                return


def deliver(node: Counted, stream: str, cls: type[msgs.Message], handler: Handler,
            data: bytes) -> None:
    """Count, decode and hand a message to its handler (under the node's lock); a bad message
    or a failing handler is counted on ``node``, logged and dropped (the real node and the
    test double both deliver through this)."""
    node.received[stream] += 1
    try:
        msg = msgs.decode(data, cls)
    except msgs.MessageError as exc:
        node.rejected[stream] += 1
        node.bad_log.warning(stream, f"rejected message on {stream}: {exc}")
        return
    if msg.t > node.sim_time:
        node.sim_time = msg.t
    try:
        handler(msg)
    except Exception:
        node.rejected[stream] += 1
        node.bad_log.warning("handler:" + stream, f"handler for {stream} failed:\n"
                             + traceback.format_exc(limit=4))



def setup_logging(service: str, level: str = "INFO") -> None:
    """One log format for every process: time, level, service, message."""
    logging.basicConfig(level=getattr(logging, level.upper(), logging.INFO),
                        format=f"%(asctime)s %(levelname).1s {service}: %(message)s",
                        datefmt="%H:%M:%S")
