"""The `roboinfant` command, one module per command family: `up` (up, demo, bringup, run),
`network` (router, certs), `live` (topics, nodes, echo, hz, pub, call), `recordings` (record,
info, recover, replay, diff, cat, video, export, babyhood fit) and `learning` (train, eval;
`youth` for its youth parts)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable

from roboinfant.cli import learning, live, network, recordings, up
from roboinfant.cli.common import CliError
from roboinfant.cli.errors import check_outputs
from roboinfant.messages.topics import services

__all__ = ["CliError", "main", "build_parser"]
FAMILIES = (up, recordings, learning, network, live)


def build_parser() -> argparse.ArgumentParser:
    """The whole command line."""
    p = argparse.ArgumentParser(prog="roboinfant", description="bring up a one-eyed robo-infant")
    p.add_argument("--graph", metavar="GRAPH", help="first, before the command: add the "
                   "services a graph names from users' modules, so that the command knows "
                   "their streams and messages (docs/your-own-service.md)")
    sub = p.add_subparsers(dest="command", required=True)
    for family in FAMILIES:
        family.add_parsers(sub)
    return p


def _added_services(argv: list[str]) -> list[str]:
    """Add the services a graph names from users' modules, for a command given
    ``--graph GRAPH`` first (`roboinfant --graph G echo STREAM`) or run by a launcher
    (user_services.ENV); the rest of ``argv``."""
    from roboinfant.runtime import user_services
    user_services.add_from_env()
    if argv[:1] == ["--graph"] or (argv[:1] and argv[0].startswith("--graph=")):
        if argv[0] == "--graph":
            if len(argv) < 2:
                raise ValueError("--graph needs a graph (a file or a name in compose/)")
            name, argv = argv[1], argv[2:]
        else:
            name, argv = argv[0].split("=", 1)[1], argv[1:]
        from roboinfant.tools.graph import load_graph
        load_graph(name)
    return argv


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `roboinfant` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        argv = _added_services(argv)
    except ValueError as exc:
        print(f"roboinfant: {exc}", file=sys.stderr)
        return 1
    parser = build_parser()
    if argv[:1] == ["run"] and (len(argv) == 1 or argv[1] in ("-h", "--help")):
        print("usage: roboinfant run SERVICE [--connect tcp/HOST:7447] [service flags...]\n\n"
              "Run one service in this process against a router elsewhere.\n"
              f"services: {', '.join(services())}\n"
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
    handlers: dict[str, Callable[[argparse.Namespace], int]] = {}
    for family in FAMILIES:
        handlers.update(family.HANDLERS)
    try:
        check_outputs(args)
        if args.command == "run":
            return up.cmd_run(args, rest)
        if args.command == "record":
            return recordings.cmd_record(args, rest)
        return handlers[args.command](args)
    except CliError as exc:
        print(f"roboinfant {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # Ctrl-C in a command's own work (training, an evaluation)
        print(f"roboinfant {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `roboinfant info run.mcap | head`: the reader has had enough
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's own flush is quiet too
        return 0
