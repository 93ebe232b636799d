"""The `roboinfant` command: up, run, topics, echo, hz, demo."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import os
import queue
import shlex
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable

from roboinfant import bus, graph, msgs, topics
from roboinfant.cli_errors import CliError  # noqa: E402  (shared with cli_youth)
from roboinfant.topics import SERVICES

__all__ = ["CliError", "main", "build_parser"]


def _interruptible(stop: threading.Event) -> None:
    def _h(_s: int, _f: object) -> None:
        stop.set()
    signal.signal(signal.SIGINT, _h)
    signal.signal(signal.SIGTERM, _h)


# -- up / demo ---------------------------------------------------------------------------------
def add_up_arguments(p: argparse.ArgumentParser) -> None:
    """Flags of `roboinfant up`."""
    p.add_argument("graph", nargs="?", default="babyhood",
                   help="process graph: a name in compose/ or a TOML file (default: babyhood)")
    p.add_argument("--duration", type=float, default=None, help="stop after S seconds")
    p.add_argument("--seed", type=int, default=0, help="seed for world_sim and learner")
    p.add_argument("--robot", default=topics.DEFAULT_ROBOT, help="robot name")
    p.add_argument("-l", "--listen", default=None,
                   help="endpoint of the embedded router (default: the graph's [bus] router "
                        f"with --host, else {bus.DEFAULT_ENDPOINT})")
    p.add_argument("--host", default=None, metavar="NAME",
                   help="start only this host's share of the graph (its [services.X] host); "
                        "the router's host runs the router")
    p.add_argument("-e", "--connect", default=None, metavar="ENDPOINT",
                   help="with --host on another host than the router's: the router to join "
                        "(default: the graph's [bus] router)")
    p.add_argument("--certs", default=None, metavar="DIR",
                   help="certificate directory (roboinfant certs): mutual TLS and access "
                        "control (default: the graph's [bus] certs)")
    p.add_argument("--insecure", action="store_true",
                   help="listen beyond the loopback without certificates")
    p.add_argument("--monitor", action=argparse.BooleanOptionalAction, default=True,
                   help="print stream rates and the flow field every 2 s")
    p.add_argument("--clock", choices=("lockstep", "realtime"), default=None,
                   help="override the graph's clock: lockstep, or realtime at 30 Hz")
    p.add_argument("--policy", default=None, metavar="FILE.npz",
                   help="policy for the learner: pursuit.npz (childhood) or youth.npz (youth)")
    p.add_argument("--model", default=None, metavar="FILE.npz",
                   help="babyhood's sensorimotor.npz for the tracker's obstacle detection "
                        "(youth)")
    p.add_argument("--record", default=None, metavar="FILE.mcap",
                   help="record every stream to this MCAP file")
    p.add_argument("--frames", type=int, default=None,
                   help="stop after world_sim has published this many frames")
    p.add_argument("--max-restarts", type=int, default=5, help="restarts per service")
    p.add_argument("--ready-timeout", type=float, default=60.0,
                   help="seconds to wait for every service's liveliness token")
    for svc in SERVICES:
        p.add_argument(f"--{svc.replace('_', '-')}-args", dest=f"{svc}_args", default="",
                       help=f"extra flags for {svc}, one string")


def _check_model(path: str) -> None:
    """A babyhood model the tracker can use, or CliError naming the file (before any process
    starts: a tracker that cannot load it would only crash-loop)."""
    from roboinfant.actions import CAMERA_HEIGHT, CAMERA_WIDTH
    from roboinfant.tracker.core import TrackerConfig, empty_flow
    from roboinfant.tracker.obstacles import load_model
    size = (CAMERA_HEIGHT, CAMERA_WIDTH)
    try:
        load_model(path, empty_flow(TrackerConfig(), *size).centers, size)
    except ValueError as exc:
        raise CliError(f"--model: {exc}") from None


def _check_policy(path: str, g: graph.Graph) -> None:
    """A policy file of the kind the graph's learner loads, or CliError naming the file."""
    from roboinfant.learner import policy_file, youth
    learner = next((s.args for s in g.services if s.name == "learner"), ())
    youthful = "youth" in learner
    try:
        youth.load(path) if youthful else policy_file.load_policy(path)
    except ValueError as exc:
        raise CliError(f"--policy: {exc}") from None


def cmd_up(args: argparse.Namespace) -> int:
    """Start the embedded router and the graph's services; stop them all at the end."""
    from roboinfant.launcher import Launcher
    from roboinfant.monitor import Monitor
    try:
        whole = graph.load_graph(args.graph)
        g = whole.share(getattr(args, "host", None))
    except ValueError as exc:
        raise CliError(str(exc)) from None
    host = getattr(args, "host", None)
    runs_router = host is None or host == whole.router_host
    if runs_router:
        if getattr(args, "connect", None):
            raise CliError(f"--connect: host {host or '(this one)'} runs the router; use "
                           "--listen to say where")
        endpoint = args.listen or (whole.router if host else None) or bus.DEFAULT_ENDPOINT
    else:
        if args.listen:
            raise CliError(f"--listen: host {host} joins the router on host "
                           f"{whole.router_host}; use --connect to say where it is")
        endpoint = args.connect or whole.router
    if not g.services:
        raise CliError(f"host {host} runs no service of graph {whole.name}")
    certs = getattr(args, "certs", None) or whole.certs or None
    if certs:
        from roboinfant import security
        try:
            security.check_certs(certs, "router" if runs_router else "launcher")
        except ValueError as exc:
            raise CliError(str(exc)) from None
        if endpoint.startswith("tcp/"):
            endpoint = "tls/" + endpoint[4:]
        if not endpoint.startswith("tls/"):
            raise CliError(f"{endpoint}: with certificates the bus runs on tls/HOST:PORT")
    elif runs_router and not _loopback(endpoint) and not getattr(args, "insecure", False):
        raise CliError(f"--listen {endpoint}: beyond the loopback the bus needs certificates "
                       "(the graph's [bus] certs, or --certs DIR from `roboinfant certs`); "
                       "--insecure listens there without them")
    if getattr(args, "clock", None):
        g = dataclasses.replace(g, clock=args.clock)
    if args.duration is not None and args.duration <= 0:
        raise CliError("--duration must be positive")
    try:  # split as a shell would: --tracker-args "--x 'a b'" gives --x, a b
        extra = {s: shlex.split(getattr(args, f"{s}_args")) for s in SERVICES}
    except ValueError as exc:
        raise CliError(f"--<service>-args: {exc}") from None
    if getattr(args, "policy", None):
        if not os.path.isfile(args.policy):
            raise CliError(f"--policy {args.policy}: no such file")
        _check_policy(args.policy, g)
        extra["learner"] += ["--policy", os.path.abspath(args.policy)]
    if getattr(args, "model", None):
        _check_model(args.model)
        extra["tracker"] += ["--model", os.path.abspath(args.model)]
    if args.frames is not None:
        if args.frames < 1:
            raise CliError("--frames must be >= 1")
        extra["world_sim"] += ["--max-frames", str(args.frames)]
    if args.record:
        parent = os.path.dirname(os.path.abspath(args.record))
        if not os.path.isdir(parent):
            raise CliError(f"cannot record to {args.record}: no directory {parent}")
    launcher = Launcher(g, endpoint, robot=args.robot, seed=args.seed,
                        max_restarts=args.max_restarts, ready_timeout=args.ready_timeout,
                        extra=extra, record=args.record, router=runs_router,
                        everyone=tuple(s.name for s in whole.services), host=host,
                        certs=os.path.abspath(certs) if certs else None)
    monitors: list[Monitor] = []
    subs: list[object] = []

    def on_ready(session) -> None:
        if args.monitor:
            monitors.append(Monitor(session, args.robot, launcher.out, launcher._lock))
        if args.frames is not None:
            def on_event(sample) -> None:
                try:
                    ev = msgs.decode(sample.payload.to_bytes(), msgs.SimEvent)
                except msgs.MessageError:
                    return
                if ev.kind == "episode_end" and ev.detail == "max_frames":
                    launcher.say(f"world_sim published its {args.frames} frames: stopping")
                    launcher.stop_event.set()
            subs.append(session.declare_subscriber(topics.key("sim/event", args.robot),
                                                   on_event))

    try:
        code = launcher.run(args.duration, on_ready=on_ready, before_stop=lambda: [
            sub.undeclare() for sub in subs])
    finally:
        for m in monitors:
            m.close()
    launcher.say(f"stopped all services; exit code {code}")
    return code


def _loopback(endpoint: str) -> bool:
    host = endpoint.partition("/")[2].rpartition(":")[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def cmd_certs(args: argparse.Namespace) -> int:
    """A CA and one certificate per identity (the router, each service, each tool)."""
    from roboinfant import security
    hosts = [h for part in args.hosts for h in part.split(",") if h]
    if os.path.exists(os.path.join(args.dir, "ca.pem")) and not args.force:
        raise CliError(f"{args.dir} already holds a CA (ca.pem); --force makes a new one "
                       "(every host then needs the new directory)")
    try:
        written = security.make_certs(args.dir, hosts, days=args.days)
    except OSError as exc:
        raise CliError(f"cannot write certificates to {args.dir}: {exc.strerror}") from None
    print(f"wrote a CA and {len(security.IDENTITIES)} identities "
          f"({', '.join(security.IDENTITIES)}) to {args.dir}: {len(written)} files; the "
          f"router's certificate names 127.0.0.1, localhost"
          + (f", {', '.join(hosts)}" if hosts else ""))
    print("copy the directory to every host except ca-key.pem, which signs new identities "
          "(the *-key.pem files are secrets)")
    return 0


def cmd_bringup(args: argparse.Namespace) -> int:
    """Babyhood, childhood and youth in order, each from the last one's files; the report."""
    from roboinfant import bringup
    t0 = time.monotonic()
    try:
        run = bringup.bringup(args.out, args.seed, args.quick, args.force, args.listen,
                              say=lambda text: print(f"[bringup] {text}", flush=True))
    except bringup.StageError as exc:
        raise CliError(f"{exc} (what earlier stages wrote is kept in {args.out})") from None
    except OSError as exc:
        raise CliError(f"cannot write the run to {args.out}: {exc.strerror or exc}") from None
    n = run.numbers
    print(f"[bringup] done in {(time.monotonic() - t0) / 60:.1f} min")
    for stage, keys in (("babyhood", ("top2_energy", "r2_forward", "r2_turn")),
                        ("childhood", ("pixels_success", "bus_success", "lem_speedup",
                                       "lem_speedup_hardest")),
                        ("avoid", ("tracking_success",)),
                        ("youth", ("success", "collisions", "pursuit_only_collisions",
                                   "bus_success"))):
        vals = " ".join(f"{k}={n.get(stage, {}).get(k, float('nan')):.3f}" for k in keys)
        print(f"BRINGUP stage={stage} {vals}")
    print(f"report: {os.path.join(args.out, 'report.html')}")
    return 0


def cmd_video(args: argparse.Namespace) -> int:
    """The robot's-eye view of a recording as an MP4: flow arrows, target box, candidates."""
    from roboinfant import record, video
    try:
        n = video.write_video(args.output, (video.annotate(v) for v in video.views(
            _file(args.file), args.robot, args.start, args.end)), fps=args.fps)
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(str(exc)) from None
    if n == 0:
        raise CliError(f"{args.file}: no camera frames between {args.start} and {args.end} s")
    print(f"wrote {n} frames to {args.output}")
    return 0


def cmd_router(args: argparse.Namespace) -> int:
    """A standalone zenoh router (what `up` embeds), until Ctrl-C or SIGTERM. Its config file is
    zenohd's: `zenohd -c FILE` serves the same bus."""
    listen = tuple(args.listen) or (("tls/" if args.certs else "tcp/")
                                    + bus.DEFAULT_ENDPOINT.split("/", 1)[1],)
    cfg = bus.BusConfig(mode="router", listen=listen, zenoh_config=args.zenoh_config,
                        certs=os.path.abspath(args.certs) if args.certs else None,
                        identity="router")
    if args.print_config:  # for a stock zenohd: zenohd -c FILE
        print(json.dumps(bus.config_dict(cfg), indent=2))
        return 0
    try:
        cfg.validate()
        session = bus.open_session(cfg)
    except (ValueError, ConnectionError) as exc:
        raise CliError(str(exc)) from None
    stop = threading.Event()
    _interruptible(stop)
    try:
        print(f"router {session.zid()} listening on {', '.join(cfg.listen)}"
              + (f" (config {cfg.zenoh_config})" if cfg.zenoh_config else ""), flush=True)
        stop.wait()
    finally:
        session.close()
    print("router stopped", flush=True)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on the embedded defaults: wander with recording, then fit babyhood."""
    os.makedirs(args.out, exist_ok=True)
    mcap_path = os.path.join(args.out, "babyhood.mcap")
    if os.path.exists(mcap_path):
        os.replace(mcap_path, mcap_path + ".previous")  # keep the last run, record afresh
    ns = argparse.Namespace(graph="babyhood", duration=None, seed=args.seed,
                            robot=topics.DEFAULT_ROBOT, listen=args.listen, monitor=True,
                            max_restarts=5, ready_timeout=120.0, record=mcap_path, clock=None,
                            policy=None, model=None,
                            frames=args.frames, **{f"{s}_args": "" for s in SERVICES})
    code = cmd_up(ns)
    if code != 0:
        return code
    print(f"\n[demo] babyhood fit {mcap_path}", flush=True)
    code = cmd_babyhood_fit(argparse.Namespace(
        file=mcap_path, output=os.path.join(args.out, "sensorimotor.npz"),
        figures=os.path.join(args.out, "figures"), robot=topics.DEFAULT_ROBOT))
    if code == 0:
        print(f"[demo] figures: {os.path.join(args.out, 'figures')}/ (fig5, fig6, fig7 PNG); "
              f"model: {os.path.join(args.out, 'sensorimotor.npz')}", flush=True)
    return code


# -- run ---------------------------------------------------------------------------------------
def cmd_run(args: argparse.Namespace, rest: list[str]) -> int:
    """Run one service in this process against a router elsewhere."""
    if args.service not in SERVICES:
        raise CliError(f"unknown service {args.service!r}; known: {', '.join(SERVICES)}")
    mod = importlib.import_module(f"roboinfant.{args.service}.__main__")
    return int(mod.main(rest))


# -- introspection -----------------------------------------------------------------------------
def _open_client(args: argparse.Namespace, identity: str = "observer"):
    try:
        return bus.open_session(bus.bus_config_from_args(args, identity=identity))
    except (ValueError, ConnectionError) as exc:
        raise CliError(str(exc)) from None


def _stream_key(args: argparse.Namespace, stream: str) -> str:
    if stream not in topics.BY_NAME:
        raise CliError(f"unknown stream {stream!r}; known: {', '.join(topics.BY_NAME)}")
    return topics.key(stream, args.robot)


def _collect(args: argparse.Namespace, key: str, seconds: float | None, count: int | None,
             each: Callable[[str, bytes], None]) -> int:
    """Subscribe to ``key`` and feed (key, payload) to ``each`` on this thread until done."""
    stop = threading.Event()
    _interruptible(stop)
    inbox: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
    session = _open_client(args)
    n = 0
    try:
        sub = session.declare_subscriber(
            key, lambda s: inbox.put((str(s.key_expr), s.payload.to_bytes())))
        end = time.monotonic() + seconds if seconds else None
        while not stop.is_set() and (count is None or n < count):
            if end is not None and time.monotonic() >= end:
                break
            try:
                k, data = inbox.get(timeout=0.1)
            except queue.Empty:
                continue
            each(k, data)
            n += 1
        sub.undeclare()
    finally:
        session.close()
    return n


def cmd_topics(args: argparse.Namespace) -> int:
    """List live streams with type, publisher and rate over a few seconds."""
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}

    def each(k: str, data: bytes) -> None:
        name = topics.stream_of(k, args.robot) or k
        counts[name] += 1
        types.setdefault(name, msgs.peek_type(data) or "?")

    _collect(args, topics.key("**", args.robot), args.seconds, None, each)
    print(f"{'STREAM':<22} {'TYPE':<18} {'PUBLISHER':<10} {'RATE/s':>8} {'COUNT':>7}")
    for name in sorted(set(counts) | set(topics.BY_NAME)):
        row = topics.BY_NAME.get(name)
        if not counts[name] and not args.all:
            continue
        print(f"{name:<22} {types.get(name, row.msg.TYPE if row else '?'):<18} "
              f"{row.publisher if row else '?':<10} {counts[name] / args.seconds:>8.1f} "
              f"{counts[name]:>7}")
    if not counts:
        print(f"(no messages in {args.seconds:g} s: is anything running on the bus?)")
    return 0


def cmd_nodes(args: argparse.Namespace) -> int:
    """The live services of a robot: host and pid from their liveliness tokens, uptime and
    published rates from their health streams."""
    health: dict[str, list[msgs.Health]] = {}

    def each(k: str, data: bytes) -> None:
        try:
            h = msgs.decode(data, msgs.Health)
        except msgs.MessageError:
            return
        health.setdefault(h.service, []).append(h)

    session = _open_client(args)
    try:
        tokens = [str(r.ok.key_expr) for r in session.liveliness().get(
            topics.liveliness_key("**", args.robot), timeout=2.0) if r.ok is not None]
    finally:
        session.close()
    _collect(args, topics.key("*/health", args.robot), args.seconds, None, each)
    print(f"{'SERVICE':<10} {'HOST':<20} {'PID':>7} {'UPTIME':>8}  PUBLISHED/s")
    for key in sorted(tokens):
        name = key.split("/alive/")[-1].split("/")[0]
        where = bus.token_where(key)
        host, pid = where if where else ("?", 0)
        beats = [h for h in health.get(name, []) if h.pid == pid]
        rates = ""
        if len(beats) >= 2:
            dt = max(beats[-1].uptime - beats[0].uptime, 1e-9)
            last, first = beats[-1].published, beats[0].published
            rates = "  ".join(f"{st} {(last[st] - first.get(st, 0)) / dt:.0f}"
                              for st in sorted(last) if not st.endswith("health"))
        up = f"{beats[-1].uptime:.0f} s" if beats else "?"
        print(f"{name:<10} {host:<20} {pid:>7} {up:>8}  {rates}")
    if not tokens:
        print("(no live services: is `roboinfant up` running?)")
    return 0


class _Printer:
    """Messages as lines: a readable summary (small arrays in full, ``--full`` all), ``--json``
    (every field, one object a line) or ``--csv`` (scalar fields; arrays as JSON cells)."""

    def __init__(self, args: argparse.Namespace) -> None:
        self.json, self.csv = getattr(args, "json", False), getattr(args, "csv", False)
        self.full = getattr(args, "full", False) or self.json or self.csv
        self.header: list[str] | None = None

    def __call__(self, msg: msgs.Message, key: str = "") -> None:
        d = msgs.summarize(msg, full=self.full)
        if key:
            d = {"key": key, **d}
        if self.csv:
            import csv
            w = csv.writer(sys.stdout)
            if self.header is None:
                self.header = list(d)
                w.writerow(self.header)
            w.writerow([json.dumps(d.get(k)) if isinstance(d.get(k), (list, dict)) else d.get(k)
                        for k in self.header])
            sys.stdout.flush()
        else:
            print(json.dumps(d, default=str, separators=(",", ":") if self.json else None),
                  flush=True)


def cmd_echo(args: argparse.Namespace) -> int:
    """Print each message of a stream, decoded."""
    cls = topics.lookup(args.stream).msg if args.stream in topics.BY_NAME else None
    show = _Printer(args)

    def each(_k: str, data: bytes) -> None:
        try:
            show(msgs.decode(data, cls))
        except msgs.MessageError as exc:
            print(f"rejected: {exc}", file=sys.stderr, flush=True)

    _collect(args, _stream_key(args, args.stream), args.seconds, args.count, each)
    return 0


def period_stats(stamps: list[float]) -> tuple[float, float, float, float]:
    """(rate Hz, min, max, std of the period in s) of arrival times, as `ros2 topic hz`."""
    import numpy as np
    gaps = np.diff(np.asarray(stamps))
    if len(gaps) == 0 or gaps.mean() <= 0:
        return 0.0, 0.0, 0.0, 0.0
    return 1.0 / gaps.mean(), gaps.min(), gaps.max(), gaps.std()


def cmd_hz(args: argparse.Namespace) -> int:
    """Every second, the rate over the last ``--window`` messages and the period's spread."""
    if args.window < 2:
        raise CliError("--window must be at least 2 messages")
    stamps: list[float] = []
    last = [time.monotonic()]

    def report(final: bool = False) -> None:
        recent = stamps[-args.window:] if not final else stamps
        rate, lo, hi, sd = period_stats(recent)
        print(f"{args.stream}: {'average ' if final else ''}rate {rate:.1f} Hz  min "
              f"{1e3 * lo:.1f} ms  max {1e3 * hi:.1f} ms  std dev {1e3 * sd:.2f} ms  "
              f"window {len(recent)}", flush=True)

    def each(_k: str, _data: bytes) -> None:
        now = time.monotonic()
        stamps.append(now)
        if now - last[0] >= 1.0:
            report()
            last[0] = now

    n = _collect(args, _stream_key(args, args.stream), args.seconds, None, each)
    report(final=True)
    print(f"{args.stream}: {n} messages")
    return 0


def _typed(name: str, text: str, cls: type[msgs.Message]) -> msgs.Message:
    try:
        return msgs.from_json(cls, text)
    except msgs.MessageError as exc:
        raise CliError(f"{name}: {exc}") from None


def cmd_pub(args: argparse.Namespace) -> int:
    """Put typed messages on a stream (test injection), as `ros2 topic pub`."""
    if args.stream not in topics.BY_NAME:
        raise CliError(f"unknown stream {args.stream!r}; see `roboinfant topics --all`")
    row = topics.lookup(args.stream)
    msg = _typed(args.stream, args.message, row.msg)
    if args.count < 1 or args.rate <= 0:
        raise CliError("--count must be >= 1 and --rate positive")
    session = _open_client(args, identity="replay")
    try:
        pub = session.declare_publisher(topics.key(args.stream, args.robot))
        for i in range(args.count):
            pub.put(msgs.encode(msg, seq=i))
            if i + 1 < args.count:
                time.sleep(1.0 / args.rate)  # the asked-for rate, not a readiness wait
        pub.undeclare()
    finally:
        session.close()
    print(f"published {args.count} {row.msg.TYPE} on {args.stream}")
    return 0


def cmd_call(args: argparse.Namespace) -> int:
    """Ask a queryable (`sim/reset`) with a typed request; print the typed reply."""
    calls = {"sim/reset": (msgs.ResetRequest, msgs.ResetReply)}
    if args.name not in calls:
        raise CliError(f"unknown queryable {args.name!r}; known: {', '.join(calls)}")
    req_cls, reply_cls = calls[args.name]
    req = _typed(args.name, args.request, req_cls)
    session = _open_client(args, identity="observer")
    got = 0
    try:
        for r in session.get(topics.key(args.name, args.robot), payload=msgs.encode(req),
                             timeout=args.timeout):
            if r.ok is None:
                continue
            got += 1
            try:
                reply = msgs.decode(r.ok.payload.to_bytes(), reply_cls)
            except msgs.MessageError as exc:
                raise CliError(f"{args.name}: an unreadable reply ({exc})") from None
            _Printer(args)(reply)
            if hasattr(reply, "ok") and not reply.ok:
                return 1
    finally:
        session.close()
    if not got:
        raise CliError(f"no answer from {args.name} within {args.timeout:g} s: is world_sim "
                       "running?")
    return 0


def cmd_cat(args: argparse.Namespace) -> int:
    """A recording's messages off-line, one a line (as `mcap cat`)."""
    from roboinfant import record
    keys = [record.stream_key(s, args.robot) for s in args.streams] if args.streams else None
    show = _Printer(args)
    n = 0
    rec = record.Recording(_file(args.file))
    try:
        for ch, m in record.messages(args.file, keys, rec):
            try:
                show(msgs.decode(m.data), ch.topic)
            except msgs.MessageError as exc:
                print(f"{ch.topic}: undecodable message ({exc})", file=sys.stderr)
            n += 1
            if args.count is not None and n >= args.count:
                break
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    except BrokenPipeError:
        return 0
    if rec.problem:
        print(f"roboinfant cat: {rec.problem}; printed what came before it", file=sys.stderr)
        return 1
    return 0


# -- recordings -------------------------------------------------------------------------------
def _file(path: str) -> str:
    if not os.path.isfile(path):
        raise CliError(f"{path}: no such file")
    return path


def cmd_record(args: argparse.Namespace, rest: list[str]) -> int:
    """Run the recorder process in this process."""
    from roboinfant import recorder
    return recorder.main(rest)


def cmd_info(args: argparse.Namespace) -> int:
    """Streams, types, counts, rates, duration, sequence gaps and metadata of a recording."""
    from roboinfant import record
    try:
        rec, stats = record.info(_file(args.file))
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    total = sum(s.count for s in stats.values())
    first = min((s.first_ns for s in stats.values()), default=0)
    last = max((s.last_ns for s in stats.values()), default=0)
    print(f"file: {args.file}  ({os.path.getsize(args.file)} bytes, "
          f"{'indexed' if record.has_index(args.file) else 'no index'})")
    print(f"messages: {total}  streams: {len(stats)}  duration: {(last - first) / 1e9:.2f} s")
    print(f"{'STREAM':<34} {'TYPE':<18} {'COUNT':>7} {'RATE/s':>8} {'LOST':>5} {'RESTARTS':>8}")
    for key, s in sorted(stats.items()):
        print(f"{key:<34} {s.type:<18} {s.count:>7} {s.rate:>8.1f} "
              f"{sum(s.seqs.lost.values()):>5} {sum(s.seqs.restarts.values()):>8}")
    for name, meta in sorted(rec.metadata.items()):
        print(f"metadata {name}:")
        for k, v in sorted(meta.items()):
            print(f"  {k}: {v}")
    if rec.problem:
        print(f"roboinfant info: {rec.problem}; the {total} messages before it are listed",
              file=sys.stderr)
        return 1
    return 0


def cmd_recover(args: argparse.Namespace) -> int:
    """Write every readable message of a damaged recording into a whole file."""
    from roboinfant import record
    try:
        n, problem = record.recover(_file(args.file), args.output)
    except (record.RecordingError, OSError) as exc:
        raise CliError(str(exc)) from None
    print(f"recovered {n} messages into {args.output}"
          + (f" ({problem})" if problem else " (the file was whole)"))
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Republish a recording's bytes on the bus."""
    from roboinfant import record, replay
    if args.rate <= 0:
        raise CliError("--rate must be positive")
    for svc in args.replace:
        if svc not in SERVICES:
            raise CliError(f"--replace {svc!r}: unknown service; known: {', '.join(SERVICES)}")
    plan = replay.ReplayPlan(
        path=_file(args.file), rate=args.rate, fast=args.fast, start=args.start, end=args.end,
        streams=tuple(record.stream_key(s, args.robot) for s in args.streams)
        if args.streams else None, replace=tuple(args.replace), robot=args.robot)
    stop = threading.Event()
    _interruptible(stop)
    session = _open_client(args, identity="replay")
    total = 0
    tokens = replay.stand_in(session, plan)
    try:
        while True:
            try:
                sent, problem = replay.replay(session, plan, stop)
            except record.RecordingError as exc:
                raise CliError(str(exc)) from None
            total += sent
            if problem:
                print(f"roboinfant replay: {problem}; replayed what came before it",
                      file=sys.stderr)
            if not args.loop or stop.is_set() or sent == 0:
                break
    finally:
        for tok in tokens:
            tok.undeclare()
        session.close()
    print(f"replayed {total} messages from {args.file}")
    return 0


def cmd_diff(args: argparse.Namespace) -> int:
    """Compare two recordings message by message (exit 0 when equal)."""
    from roboinfant import record
    keys = [record.stream_key(s, args.robot) for s in args.streams] if args.streams else None
    try:
        ra, a = record.by_stream(_file(args.a), keys)
        rb, b = record.by_stream(_file(args.b), keys)
    except record.RecordingError as exc:
        raise CliError(str(exc)) from None
    differ = 0
    for key in sorted(set(a) | set(b) | set(keys or [])):
        ma, mb = a.get(key, []), b.get(key, [])
        first = next((i for i, (x, y) in enumerate(zip(ma, mb, strict=False)) if x != y), None)
        same = sum(x == y for x, y in zip(ma, mb, strict=False))
        if first is None and len(ma) == len(mb):
            print(f"{key}: equal ({len(ma)} messages)")
            continue
        differ += 1
        where = f"first difference at message {first}" if first is not None else "lengths differ"
        print(f"{key}: DIFFERENT: {len(ma)} vs {len(mb)} messages, {same} equal, {where}")
    for rec in (ra, rb):
        if rec.problem:
            print(f"roboinfant diff: {rec.problem}", file=sys.stderr)
    return 1 if differ or ra.problem or rb.problem else 0


def cmd_babyhood_fit(args: argparse.Namespace) -> int:
    """§3 off-line: averaged pmvfs (LMedS), SVD, principal motions, coefficients, figures."""
    from roboinfant import record
    from roboinfant.learner import babyhood, offline
    try:
        res = offline.fit_file(_file(args.file), args.robot)
    except (record.RecordingError, ValueError) as exc:
        raise CliError(str(exc)) from None
    if res.problem:
        print(f"roboinfant babyhood fit: {res.problem}; fitted what was readable",
              file=sys.stderr)
    babyhood.save(res.model, args.output, res.centers, res.grid_shape)
    print(f"paired {res.pairs} settled flow fields with actions; samples per action "
          f"min {res.model.counts.min()} max {res.model.counts.max()}")
    print("singular values: " + " ".join(f"{v:.2f}" for v in res.model.S[:6]) + " ...")
    print(f"model written to {args.output}")
    if args.figures:
        for p in offline.figures(res, args.figures):
            print(f"figure: {p}")
    print(f"BABYHOOD top2_energy={res.top2_energy:.4f} r2_forward={res.r2_forward:.4f} "
          f"r2_turn={res.r2_turn:.4f}")
    return 1 if res.problem else 0


# -- childhood -------------------------------------------------------------------------------
def cmd_train(args: argparse.Namespace) -> int:
    """Q-learn pursuit in the geometric world; learning curve; TRAIN line."""
    if args.task == "avoid":
        from roboinfant.cli_youth import cmd_train_avoid
        args.output = args.output or "youth.npz"
        return cmd_train_avoid(args)
    args.output = args.output or "pursuit.npz"
    from roboinfant import config as cfgmod
    from roboinfant.learner import childhood, policy_file
    from roboinfant.learner.pursuit import PursuitConfig, timed_train
    try:
        cfg = cfgmod.from_args(PursuitConfig, args)
        make = childhood.geometric_maker(cfg, args.env, seed=cfg.seed)
    except (ValueError, TypeError) as exc:
        raise CliError(str(exc)) from None
    if args.study:
        return _lem_study(args, cfg)
    print(f"training pursuit ({'LEM' if cfg.lem else 'uniform starts'}) for {cfg.total_steps} "
          f"steps in {cfg.envs} geometric worlds ({args.env})", flush=True)
    q, curve, secs = timed_train(cfg, make, childhood.progress_bar(cfg.total_steps))
    policy_file.save_policy(args.output, q, cfg, curve)
    curves = {"LEM" if cfg.lem else "uniform": curve}
    extra = ""
    if args.compare_uniform:
        other = dataclasses.replace(cfg, lem=not cfg.lem)
        print(f"training the comparison ({'LEM' if other.lem else 'uniform starts'})",
              flush=True)
        _, c2, _ = timed_train(other, make, childhood.progress_bar(other.total_steps))
        curves["LEM" if other.lem else "uniform"] = c2
        lem_c, uni_c = (curve, c2) if cfg.lem else (c2, curve)
        a, b = uni_c.steps_to(0.8), lem_c.steps_to(0.8)
        speedup = (a / b) if a and b else float("nan")
        extra = f" lem_speedup={speedup:.2f}"
        print(f"steps to 80 %: LEM {b}, uniform {a}", flush=True)
    figure = args.figure or os.path.splitext(args.output)[0] + "_curve.png"
    childhood.curve_figure(figure, curves)
    print(f"policy written to {args.output}; learning curve {figure}")
    reached = curve.steps_to(0.9)
    print(f"reached 90 % greedy success after {reached} steps" if reached else
          "did not reach 90 % greedy success", flush=True)
    final = max(curve.success) if cfg.keep_best else curve.success[-1]
    print(f"TRAIN steps={curve.steps[-1]} seconds={secs:.2f} success={final:.3f}" + extra)
    return 0


def _lem_study(args: argparse.Namespace, cfg) -> int:
    """`train pursuit --study lem`: steps to 80 % with LEM and uniform starts per task size."""
    from roboinfant.learner import childhood, lem_study
    if args.study_seeds < 1:
        raise CliError("--study-seeds must be >= 1")
    seeds = list(range(cfg.seed, cfg.seed + args.study_seeds))
    budget = cfg.total_steps
    print(f"LEM study: {len(lem_study.SIZES)} task sizes x {len(seeds)} seeds x (LEM, uniform), "
          f"up to {budget} steps each, to 80 % greedy success on each task's hard starts",
          flush=True)
    rows = lem_study.study(cfg, lambda c: childhood.geometric_maker(c, args.env, seed=c.seed),
                           seeds, budget, progress=lambda text: print("  " + text, flush=True))
    for r in rows:
        print(f"LEMSTUDY size={r.size} far={r.far} wide={r.wide} "
              f"lem_steps={lem_study.Row.typical(r.lem, budget):.0f} "
              f"uniform_steps={lem_study.Row.typical(r.uniform, budget):.0f} "
              f"lem_reached={sum(s is not None for s in r.lem)}/{len(seeds)} "
              f"uniform_reached={sum(s is not None for s in r.uniform)}/{len(seeds)}")
    hard = rows[-1]
    speed = lem_study.Row.typical(hard.uniform, budget) / lem_study.Row.typical(hard.lem, budget)
    path = args.figure or "lem_study.png"
    lem_study.figure(path, rows, budget)
    print(f"figure: {path} (runs that never reached 80 % count at the budget, {budget})")
    print(f"LEMSTUDY lem_speedup_hardest={speed:.2f}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """Success rate and mean steps of a policy beside a random policy's; EVAL line."""
    if args.task == "youth":
        from roboinfant.cli_youth import cmd_eval_youth
        if args.env is None:
            args.env = "youth"
        return cmd_eval_youth(args)
    if args.env is None:
        args.env = "target"
    from roboinfant.learner import childhood, policy_file
    if args.episodes < 1:
        raise CliError("--episodes must be >= 1")
    try:
        q, cfg = policy_file.load_policy(args.policy)
        ours = childhood.evaluate(q, cfg, args.episodes, args.pixels, args.env, args.seed)
        rnd = childhood.evaluate(None, cfg, args.episodes, args.pixels, args.env, args.seed)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    world = "pixels" if args.pixels else "geometric"
    print(f"policy {args.policy}: success {ours[0]:.3f}, mean steps to contact {ours[1]:.1f}; "
          f"random policy: success {rnd[0]:.3f} ({args.episodes} seeded in-view starts, "
          f"{args.env}, {world})")
    print(f"EVAL success={ours[0]:.3f} random_success={rnd[0]:.3f} mean_steps={ours[1]:.1f} "
          f"episodes={args.episodes} world={world}")
    return 0


# -- entry point -------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The whole command line."""
    p = argparse.ArgumentParser(prog="roboinfant", description="bring up a one-eyed robo-infant")
    sub = p.add_subparsers(dest="command", required=True)
    up = sub.add_parser("up", help="run a process graph with an embedded router")
    add_up_arguments(up)
    demo = sub.add_parser("demo", help="the main job: babyhood wandering, recorded, then fit")
    demo.add_argument("--frames", type=int, default=4000, help="frames to wander (default 4000)")
    demo.add_argument("--out", default="runs/demo", help="where the recording, model and "
                      "figures go (default runs/demo)")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("-l", "--listen", default=bus.DEFAULT_ENDPOINT)
    run = sub.add_parser("run", help="run one service against a router (its own flags follow)",
                         add_help=False)
    run.add_argument("service", help=", ".join(SERVICES))
    sub.add_parser("record", help="record streams to MCAP (see roboinfant record --help)",
                   add_help=False)
    inf = sub.add_parser("info", help="what a recording holds")
    inf.add_argument("file")
    rcv = sub.add_parser("recover", help="rewrite a damaged recording as a whole file")
    rcv.add_argument("file")
    rcv.add_argument("-o", "--output", required=True)
    rp = sub.add_parser("replay", help="republish a recording on the bus")
    rp.add_argument("file")
    rp.add_argument("--rate", type=float, default=1.0, help="speed factor of recorded timing")
    rp.add_argument("--fast", action="store_true", help="as fast as possible")
    rp.add_argument("--streams", nargs="+", default=None, help="only these streams")
    rp.add_argument("--start", type=float, default=0.0, help="seconds into the recording")
    rp.add_argument("--end", type=float, default=None, help="seconds into the recording")
    rp.add_argument("--loop", action="store_true", help="start again at the end")
    rp.add_argument("--replace", action="append", default=[], metavar="SERVICE",
                    help="leave out what SERVICE published (a live one recomputes it)")
    bus.add_bus_arguments(rp)
    df = sub.add_parser("diff", help="compare two recordings message by message")
    df.add_argument("a")
    df.add_argument("b")
    df.add_argument("--streams", nargs="+", default=None)
    df.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    from roboinfant import config as cfgmod
    from roboinfant.learner.pursuit import PursuitConfig
    tr = sub.add_parser("train", help="train pursuit or obstacle tracking/avoidance (geometric)")
    tr.add_argument("task", choices=["pursuit", "avoid"],
                    help="pursuit (childhood) or avoid (obstacle tracking, then avoidance)")
    tr.add_argument("-o", "--output", default=None,
                    help="policy file (default pursuit.npz, or youth.npz for avoid)")
    tr.add_argument("--figure", default=None, help="learning-curve PNG (default: beside -o)")
    tr.add_argument("--env", default="target", help="target or moving-target")
    tr.add_argument("--compare-uniform", action="store_true",
                    help="also train from uniform starts and print lem_speedup")
    tr.add_argument("--study", choices=["lem"], default=None,
                    help="lem: steps to 80 %% with LEM and uniform starts over task sizes "
                         "(--total-steps is each run's budget)")
    tr.add_argument("--study-seeds", type=int, default=3, help="seeds per size and method")
    cfgmod.add_arguments(tr, PursuitConfig)
    ev = sub.add_parser("eval", help="evaluate a pursuit or youth policy")
    ev.add_argument("task", choices=["pursuit", "youth"])
    ev.add_argument("--policy", required=True)
    ev.add_argument("--episodes", type=int, default=100)
    ev.add_argument("--pixels", action="store_true", help="through rendering and the tracker")
    ev.add_argument("--env", default=None,
                    help="pursuit: target or moving-target; youth: youth or youth-moving")
    ev.add_argument("--seed", type=int, default=100)
    from roboinfant import cli_youth
    cli_youth.add_parsers(tr, ev)
    bh = sub.add_parser("babyhood", help="babyhood off-line: fit FILE.mcap")
    bh_sub = bh.add_subparsers(dest="babyhood_command", required=True)
    bf = bh_sub.add_parser("fit", help="fit the sensorimotor apparatus from a recording")
    bf.add_argument("file")
    bf.add_argument("-o", "--output", default="sensorimotor.npz")
    bf.add_argument("--figures", default=None, metavar="DIR", help="write Fig. 5-7 PNGs here")
    bf.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    bu = sub.add_parser("bringup", help="the whole upbringing: babyhood, childhood, youth, "
                        "and a report")
    from roboinfant import bringup as bringup_mod
    bringup_mod.add_arguments(bu)
    vd = sub.add_parser("video", help="a recording's robot's-eye view as an MP4")
    vd.add_argument("file")
    vd.add_argument("-o", "--output", required=True)
    vd.add_argument("--start", type=float, default=0.0, help="sim seconds")
    vd.add_argument("--end", type=float, default=None, help="sim seconds")
    vd.add_argument("--fps", type=float, default=30.0)
    vd.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    ct = sub.add_parser("certs", help="a CA and one certificate per identity (secured bus)")
    ct.add_argument("dir", help="directory to write ca.pem and <identity>.pem/-key.pem to")
    ct.add_argument("--hosts", action="append", default=[], metavar="ADDR[,ADDR...]",
                    help="addresses or names the router is reached at (beyond the loopback)")
    ct.add_argument("--days", type=int, default=365, help="validity (default 365)")
    ct.add_argument("--force", action="store_true", help="replace an existing CA")
    rt = sub.add_parser("router", help="a standalone zenoh router (zenohd-compatible config)")
    rt.add_argument("-l", "--listen", action="append", default=[],
                    help=f"endpoint to listen on (default {bus.DEFAULT_ENDPOINT}); repeatable")
    rt.add_argument("-c", "--zenoh-config", default=None,
                    help="zenoh JSON5 config file, as zenohd -c takes it")
    rt.add_argument("--certs", default=None, metavar="DIR",
                    help="certificate directory: mutual TLS and the robot's access control")
    rt.add_argument("--print-config", action="store_true",
                    help="print the settings this router adds (JSON, for zenohd -c) and exit")
    pb = sub.add_parser("pub", help="put typed messages on a stream (test injection)")
    bus.add_bus_arguments(pb)
    pb.add_argument("stream", help="stream name, e.g. motor/wheels")
    pb.add_argument("message", help="JSON of the message's fields, e.g. "
                    "'{\"action\": 0, \"omega_r\": 4, \"omega_l\": 4, \"reason\": \"action\"}'")
    pb.add_argument("-n", "--count", type=int, default=1)
    pb.add_argument("-r", "--rate", type=float, default=10.0, help="Hz between copies")
    cl = sub.add_parser("call", help="ask a queryable with a typed request (sim/reset)")
    bus.add_bus_arguments(cl)
    cl.add_argument("name", help="sim/reset")
    cl.add_argument("request", nargs="?", default="{}",
                    help="JSON of the request's fields, e.g. '{\"env\": \"youth\", \"seed\": 3}'")
    cl.add_argument("--timeout", type=float, default=5.0)
    _add_print_flags(cl)
    ca = sub.add_parser("cat", help="a recording's messages, one a line (as mcap cat)")
    ca.add_argument("file")
    ca.add_argument("--streams", nargs="+", default=None)
    ca.add_argument("-n", "--count", type=int, default=None)
    ca.add_argument("--robot", default=topics.DEFAULT_ROBOT)
    _add_print_flags(ca)
    nd = sub.add_parser("nodes", help="live services: host, pid, uptime, rates")
    bus.add_bus_arguments(nd)
    nd.add_argument("--seconds", type=float, default=2.5, help="seconds of health to read")
    for name, fn_help in (("topics", "live streams, types and rates"),
                          ("echo", "print a stream's messages"), ("hz", "a stream's rate")):
        sp = sub.add_parser(name, help=fn_help)
        bus.add_bus_arguments(sp)
        if name != "topics":
            sp.add_argument("stream", help="stream name, e.g. tracker/flow")
        sp.add_argument("--seconds", type=float, default=2.0 if name == "topics" else None,
                        help="stop after S seconds")
        if name == "echo":
            sp.add_argument("-n", "--count", type=int, default=None, help="stop after N")
            _add_print_flags(sp)
        if name == "hz":
            sp.add_argument("-w", "--window", type=int, default=100,
                            help="messages the rate and period statistics are over (as "
                                 "`ros2 topic hz -w`)")
        if name == "topics":
            sp.add_argument("--all", action="store_true", help="also list silent streams")
    return p


def _add_print_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--full", action="store_true", help="every array in full")
    g.add_argument("--json", action="store_true", help="one JSON object a line, all fields")
    g.add_argument("--csv", action="store_true", help="CSV, one row a message")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `roboinfant` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if argv[:1] == ["run"] and (len(argv) == 1 or argv[1] in ("-h", "--help")):
        print("usage: roboinfant run SERVICE [--connect tcp/HOST:7447] [service flags...]\n\n"
              "Run one service in this process against a router elsewhere.\n"
              f"services: {', '.join(SERVICES)}\n"
              "`roboinfant run SERVICE --help` lists that service's flags.")
        return 0 if len(argv) > 1 else 2
    if argv[:1] == ["run"]:
        args, rest = parser.parse_known_args(argv[:2])
        rest = argv[2:]
    elif argv[:1] == ["record"]:
        args, rest = parser.parse_known_args(argv[:1])
        rest = argv[1:]
    else:
        args, rest = parser.parse_args(argv), []
    handlers: dict[str, Callable[[argparse.Namespace], int]] = {
        "up": cmd_up, "demo": cmd_demo, "topics": cmd_topics, "nodes": cmd_nodes,
        "router": cmd_router, "certs": cmd_certs, "bringup": cmd_bringup, "video": cmd_video,
        "echo": cmd_echo, "hz": cmd_hz, "pub": cmd_pub, "call": cmd_call, "cat": cmd_cat,
        "info": cmd_info, "recover": cmd_recover, "replay": cmd_replay, "diff": cmd_diff,
        "babyhood": cmd_babyhood_fit, "train": cmd_train, "eval": cmd_eval,
    }
    try:
        if args.command == "run":
            return cmd_run(args, rest)
        if args.command == "record":
            return cmd_record(args, rest)
        return handlers[args.command](args)
    except CliError as exc:
        print(f"roboinfant {args.command}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
