"""`topics`, `nodes`, `echo`, `hz`, `pub` and `call`: looking at and poking a live bus."""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from collections.abc import Callable

from roboinfant.cli.common import (
    CliError,
    Printer,
    add_print_flags,
    collect,
    open_client,
    open_sender,
    stream_key,
    typed,
)
from roboinfant.cli.errors import at_least, positive
from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus, liveliness


def cmd_topics(args: argparse.Namespace) -> int:
    """List live streams with type, publisher and rate over a few seconds."""
    counts: Counter[str] = Counter()
    types: dict[str, str] = {}

    def each(k: str, data: bytes) -> None:
        name = topics.stream_of(k, args.robot) or k
        counts[name] += 1
        types.setdefault(name, msgs.peek_type(data) or "?")

    collect(args, topics.key("**", args.robot), args.seconds, None, each)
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

    session = open_client(args)
    try:
        tokens = [str(r.ok.key_expr) for r in session.liveliness().get(
            topics.liveliness_key("**", args.robot), timeout=2.0) if r.ok is not None]
    finally:
        session.close()
    collect(args, topics.key("*/health", args.robot), args.seconds, None, each)
    print(f"{'SERVICE':<10} {'HOST':<20} {'PID':>7} {'UPTIME':>8}  PUBLISHED/s")
    for key in sorted(tokens):
        name = key.split("/alive/")[-1].split("/")[0]
        where = liveliness.token_where(key)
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


def cmd_echo(args: argparse.Namespace) -> int:
    """Print each message of a stream, decoded."""
    cls = topics.lookup(args.stream).msg if args.stream in topics.BY_NAME else None
    show = Printer(args)

    def each(_k: str, data: bytes) -> None:
        try:
            show(msgs.decode(data, cls))
        except msgs.MessageError as exc:
            print(f"rejected: {exc}", file=sys.stderr, flush=True)

    collect(args, stream_key(args, args.stream), args.seconds, args.count, each)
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

    n = collect(args, stream_key(args, args.stream), args.seconds, None, each)
    report(final=True)
    print(f"{args.stream}: {n} messages")
    return 0


def cmd_pub(args: argparse.Namespace) -> int:
    """Put typed messages on a stream (test injection), as `ros2 topic pub`."""
    if args.stream not in topics.BY_NAME:
        raise CliError(f"unknown stream {args.stream!r}; see `roboinfant topics --all`")
    row = topics.lookup(args.stream)
    msg = typed(args.stream, args.message, row.msg)
    session, pool = open_sender(args, identity="replay")
    try:
        pub = session.declare_publisher(topics.key(args.stream, args.robot))
        for i in range(args.count):
            data = msgs.encode(msg, seq=i)
            pub.put(data if pool is None else pool.payload(data))
            if i + 1 < args.count:
                time.sleep(1.0 / args.rate)  # the asked-for rate, not a readiness wait
        bus.drain(session, args.robot)
        if pool is not None:
            pool.released(30.0)  # its buffers die with it
        pub.undeclare()
    finally:
        session.close()
    print(f"published {args.count} {row.msg.TYPE} on {args.stream}")
    return 0


def cmd_call(args: argparse.Namespace) -> int:
    """Ask a queryable (`sim/reset`) with a typed request; print the typed reply."""
    calls = {"sim/reset": (msgs.ResetRequest, msgs.ResetReply),
             "recorder/pause": (msgs.RecorderRequest, msgs.RecorderReply),
             "recorder/resume": (msgs.RecorderRequest, msgs.RecorderReply),
             "recorder/snapshot": (msgs.RecorderRequest, msgs.RecorderReply),
             **{f"replay/{q}": (msgs.ReplayRequest, msgs.ReplayReply)
                for q in ("pause", "resume", "seek", "rate")}}
    if args.name not in calls:
        raise CliError(f"unknown queryable {args.name!r}; known: {', '.join(calls)}")
    req_cls, reply_cls = calls[args.name]
    req = typed(args.name, args.request, req_cls)
    session = open_client(args, identity="observer")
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
            Printer(args)(reply)
            if hasattr(reply, "ok") and not reply.ok:
                return 1
    finally:
        session.close()
    if not got:
        raise CliError(f"no answer from {args.name} within {args.timeout:g} s: is "
                       f"{topics.QUERYABLES[args.name]} running?")
    return 0


def add_parsers(sub) -> None:
    """This family's subcommands."""
    pb = sub.add_parser("pub", help="put typed messages on a stream (test injection)")
    bus.add_bus_arguments(pb)
    pb.add_argument("stream", help="stream name, e.g. motor/wheels")
    pb.add_argument("message", help="JSON of the message's fields, e.g. "
                    "'{\"action\": 0, \"omega_r\": 4, \"omega_l\": 4, \"reason\": \"action\"}'")
    pb.add_argument("-n", "--count", type=at_least(1), default=1)
    pb.add_argument("-r", "--rate", type=positive, default=10.0, help="Hz between copies")
    cl = sub.add_parser("call", help="ask a queryable with a typed request (sim/reset, "
                        "recorder/pause|resume|snapshot, replay/pause|resume|seek|rate)")
    bus.add_bus_arguments(cl)
    cl.add_argument("name", help="sim/reset, recorder/pause, recorder/resume, "
                    "recorder/snapshot, replay/pause, replay/resume, replay/seek "
                    "('{\"seconds\": 12}') or replay/rate ('{\"rate\": 2}')")
    cl.add_argument("request", nargs="?", default="{}",
                    help="JSON of the request's fields, e.g. '{\"env\": \"youth\", \"seed\": 3}'")
    cl.add_argument("--timeout", type=positive, default=5.0)
    add_print_flags(cl)
    nd = sub.add_parser("nodes", help="live services: host, pid, uptime, rates")
    bus.add_bus_arguments(nd)
    nd.add_argument("--seconds", type=positive, default=2.5, help="seconds of health to read")
    for name, fn_help in (("topics", "live streams, types and rates"),
                          ("echo", "print a stream's messages"), ("hz", "a stream's rate")):
        sp = sub.add_parser(name, help=fn_help)
        bus.add_bus_arguments(sp)
        if name != "topics":
            sp.add_argument("stream", help="stream name, e.g. tracker/flow")
        sp.add_argument("--seconds", type=positive, default=2.0 if name == "topics" else None,
                        help="stop after S seconds")
        if name == "echo":
            sp.add_argument("-n", "--count", type=at_least(1), default=None, help="stop after N")
            add_print_flags(sp)
        if name == "hz":
            sp.add_argument("-w", "--window", type=at_least(2), default=100,
                            help="messages the rate and period statistics are over (as "
                                 "`ros2 topic hz -w`)")
        if name == "topics":
            sp.add_argument("--all", action="store_true", help="also list silent streams")


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "topics": cmd_topics,
    "nodes": cmd_nodes,
    "echo": cmd_echo,
    "hz": cmd_hz,
    "pub": cmd_pub,
    "call": cmd_call,
}
