"""The `roboinfant` command: up, run, topics, echo, hz, demo."""

from __future__ import annotations

import argparse
import importlib
import json
import queue
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Callable

from roboinfant import bus, graph, msgs, topics
from roboinfant.topics import SERVICES


class CliError(Exception):
    """A user-facing error: printed as one line, exit code 1."""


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
    p.add_argument("-l", "--listen", default=bus.DEFAULT_ENDPOINT,
                   help=f"endpoint of the embedded router (default {bus.DEFAULT_ENDPOINT})")
    p.add_argument("--monitor", action=argparse.BooleanOptionalAction, default=True,
                   help="print stream rates and the flow field every 2 s")
    p.add_argument("--max-restarts", type=int, default=5, help="restarts per service")
    p.add_argument("--ready-timeout", type=float, default=60.0,
                   help="seconds to wait for every service's liveliness token")
    for svc in SERVICES:
        p.add_argument(f"--{svc.replace('_', '-')}-args", dest=f"{svc}_args", default="",
                       help=f"extra flags for {svc}, one string")


def cmd_up(args: argparse.Namespace) -> int:
    """Start the embedded router and the graph's services; stop them all at the end."""
    from roboinfant.launcher import Launcher
    from roboinfant.monitor import Monitor
    try:
        g = graph.load_graph(args.graph)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.duration is not None and args.duration <= 0:
        raise CliError("--duration must be positive")
    extra = {s: getattr(args, f"{s}_args").split() for s in SERVICES}
    launcher = Launcher(g, args.listen, robot=args.robot, seed=args.seed,
                        max_restarts=args.max_restarts, ready_timeout=args.ready_timeout,
                        extra=extra)
    monitors: list[Monitor] = []

    def on_ready(session: object) -> None:
        if args.monitor:
            monitors.append(Monitor(session, args.robot, launcher.out, launcher._lock))

    try:
        code = launcher.run(args.duration, on_ready=on_ready)
    finally:
        for m in monitors:
            m.close()
    launcher.say(f"stopped all services; exit code {code}")
    return code


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on the embedded defaults: babyhood wandering for a while."""
    ns = argparse.Namespace(graph="babyhood", duration=args.duration, seed=args.seed,
                            robot=topics.DEFAULT_ROBOT, listen=args.listen, monitor=True,
                            max_restarts=5, ready_timeout=120.0,
                            **{f"{s}_args": "" for s in SERVICES})
    return cmd_up(ns)


# -- run ---------------------------------------------------------------------------------------
def cmd_run(args: argparse.Namespace, rest: list[str]) -> int:
    """Run one service in this process against a router elsewhere."""
    if args.service not in SERVICES:
        raise CliError(f"unknown service {args.service!r}; known: {', '.join(SERVICES)}")
    mod = importlib.import_module(f"roboinfant.{args.service}.__main__")
    return int(mod.main(rest))


# -- introspection -----------------------------------------------------------------------------
def _open_client(args: argparse.Namespace):
    try:
        return bus.open_session(bus.bus_config_from_args(args))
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


def cmd_echo(args: argparse.Namespace) -> int:
    """Print each message of a stream, decoded, arrays summarised."""
    cls = topics.lookup(args.stream).msg if args.stream in topics.BY_NAME else None

    def each(_k: str, data: bytes) -> None:
        try:
            print(json.dumps(msgs.summarize(msgs.decode(data, cls)), default=str), flush=True)
        except msgs.MessageError as exc:
            print(f"rejected: {exc}", flush=True)

    _collect(args, _stream_key(args, args.stream), args.seconds, args.count, each)
    return 0


def cmd_hz(args: argparse.Namespace) -> int:
    """Print a stream's message rate every second."""
    stamps: list[float] = []
    last = [time.monotonic()]

    def each(_k: str, _data: bytes) -> None:
        now = time.monotonic()
        stamps.append(now)
        if now - last[0] >= 1.0:
            recent = [s for s in stamps if s > now - args.window]
            span = recent[-1] - recent[0] if len(recent) > 1 else 0.0
            rate = (len(recent) - 1) / span if span > 0 else 0.0
            print(f"{args.stream}: {rate:.1f} Hz over {len(recent)} messages", flush=True)
            last[0] = now

    n = _collect(args, _stream_key(args, args.stream), args.seconds, None, each)
    span = stamps[-1] - stamps[0] if len(stamps) > 1 else 0.0
    rate = (n - 1) / span if span > 0 else 0.0
    print(f"{args.stream}: average {rate:.1f} Hz, {n} messages")
    return 0


# -- entry point -------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    """The whole command line."""
    p = argparse.ArgumentParser(prog="roboinfant", description="bring up a one-eyed robo-infant")
    sub = p.add_subparsers(dest="command", required=True)
    up = sub.add_parser("up", help="run a process graph with an embedded router")
    add_up_arguments(up)
    demo = sub.add_parser("demo", help="the main job: babyhood on the embedded defaults")
    demo.add_argument("--duration", type=float, default=20.0, help="seconds (default 20)")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("-l", "--listen", default=bus.DEFAULT_ENDPOINT)
    run = sub.add_parser("run", help="run one service against a router (its own flags follow)",
                         add_help=False)
    run.add_argument("service", help=", ".join(SERVICES))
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
        if name == "hz":
            sp.add_argument("--window", type=float, default=5.0, help="seconds averaged")
        if name == "topics":
            sp.add_argument("--all", action="store_true", help="also list silent streams")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `roboinfant` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if argv[:1] == ["run"]:
        args, rest = parser.parse_known_args(argv[:2])
        rest = argv[2:]
    else:
        args, rest = parser.parse_args(argv), []
    handlers: dict[str, Callable[[argparse.Namespace], int]] = {
        "up": cmd_up, "demo": cmd_demo, "topics": cmd_topics, "echo": cmd_echo, "hz": cmd_hz,
    }
    try:
        if args.command == "run":
            return cmd_run(args, rest)
        return handlers[args.command](args)
    except CliError as exc:
        print(f"roboinfant {args.command}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
