"""What the commands share: the one-line error, opening a client, reading a stream, printing
messages."""

from __future__ import annotations

import argparse
import json
import os
import queue
import sys
import threading
import time
from collections.abc import Callable

from roboinfant.cli.errors import CliError
from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus
from roboinfant.runtime.signals import StopSignals

__all__ = ["CliError"]


def interruptible(stop: threading.Event) -> StopSignals:
    """SIGINT/SIGTERM set ``stop`` while the returned (started) handlers are not closed."""
    return StopSignals(lambda _signum: stop.set()).start()


def open_client(args: argparse.Namespace, identity: str = "observer"):
    """A zenoh session as the command's flags say."""
    try:
        return bus.open_session(bus.bus_config_from_args(args, identity=identity))
    except (ValueError, ConnectionError) as exc:
        raise CliError(str(exc)) from None


def open_sender(args: argparse.Namespace, identity: str):
    """A session for a command that sends (``replay``, ``pub``), and its shared-memory pool
    (``shm.SharedPool``; None: off by --no-shm or the config, or /dev/shm unusable, said in
    one line on stderr). Before it exits the command waits for ``pool.released``: its
    buffers die with it."""
    def warn(text: str) -> None:
        print(f"roboinfant: {text}", file=sys.stderr)
    try:
        cfg, pool = bus.open_pool(bus.bus_config_from_args(args, identity=identity), warn)
        return bus.open_session(cfg), pool
    except (ValueError, ConnectionError) as exc:
        raise CliError(str(exc)) from None


def stream_key(args: argparse.Namespace, stream: str) -> str:
    if stream not in topics.BY_NAME:
        raise CliError(f"unknown stream {stream!r}; known: {', '.join(topics.BY_NAME)}")
    return topics.key(stream, args.robot)


def collect(args: argparse.Namespace, key: str, seconds: float | None, count: int | None,
             each: Callable[[str, bytes], None]) -> int:
    """Subscribe to ``key`` and feed (key, payload) to ``each`` on this thread until done."""
    stop = threading.Event()
    inbox: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
    session = open_client(args)
    stop_signals = interruptible(stop)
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
        stop_signals.close()
    return n


class Printer:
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


def typed(name: str, text: str, cls: type[msgs.Message]) -> msgs.Message:
    try:
        return msgs.from_json(cls, text)
    except msgs.MessageError as exc:
        raise CliError(f"{name}: {exc}") from None


def existing_file(path: str) -> str:
    """``path`` if it is a file, or a directory (a split recording's); else CliError."""
    if not (os.path.isfile(path) or os.path.isdir(path)):
        raise CliError(f"{path}: no such file or directory")
    return path


def add_print_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--full", action="store_true", help="every array in full")
    g.add_argument("--json", action="store_true", help="one JSON object a line, all fields")
    g.add_argument("--csv", action="store_true", help="CSV, one row a message")


def loopback(endpoint: str) -> bool:
    """True for an endpoint on the loopback (127.x, localhost, ::1)."""
    host = endpoint.partition("/")[2].rpartition(":")[0].strip("[]")
    return host in ("localhost", "::1") or host.startswith("127.")


def say(text: str) -> None:
    """A line of a job's progress, as it comes (a log sees it at once)."""
    print(text, flush=True)


def world_of(args: argparse.Namespace) -> str:
    """`eval`'s world from its flags: bus, local, pixels or geometric; CliError for two."""
    chosen = [w for w in ("bus", "local", "pixels") if getattr(args, w, False)]
    if len(chosen) > 1:
        raise CliError(f"--{chosen[0]} and --{chosen[1]}: choose one (the bus and the local "
                       "bus run the pixel pipeline)")
    return chosen[0] if chosen else "geometric"


def on_bus(args: argparse.Namespace, run: Callable) -> list:
    """``run(log)`` for `eval --bus` and `--local`: the router kept on the loopback, the
    services' output to ``--bus-log`` (or nowhere), a run that ends early as one CliError
    line."""
    flag = "--local" if getattr(args, "local", False) else "--bus"
    if flag == "--bus" and not loopback(args.listen):
        raise CliError(f"--listen {args.listen}: the evaluation's router stays on the loopback")
    log = open(args.bus_log or os.devnull, "w")  # noqa: SIM115
    try:
        return run(log)
    except RuntimeError as exc:
        raise CliError(f"{flag}: {exc}" + (f"; see {args.bus_log}" if args.bus_log else
                                           "; --bus-log FILE keeps the services' output")
                       ) from None
    finally:
        log.close()
