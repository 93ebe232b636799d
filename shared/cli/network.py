"""`router` and `certs`: a standalone router and a secured bus's certificates."""

from __future__ import annotations

import argparse
import json
import os
import threading
from collections.abc import Callable

import zenoh

from roboinfant.cli.common import (
    CliError,
    interruptible,
    loopback,
)
from roboinfant.cli.errors import at_least
from roboinfant.runtime import bus


def cmd_certs(args: argparse.Namespace) -> int:
    """A CA and one certificate per identity (the router, each service, each tool)."""
    from roboinfant.runtime import security
    hosts = [h for part in args.hosts for h in part.split(",") if h]
    if os.path.exists(os.path.join(args.dir, "ca.pem")) and not args.force:
        raise CliError(f"{args.dir} already holds a CA (ca.pem); --force makes a new one "
                       "(every host then needs the new directory)")
    try:
        written = security.make_certs(args.dir, hosts, days=args.days)
    except OSError as exc:
        raise CliError(f"cannot write certificates to {args.dir}: {exc.strerror}") from None
    print(f"wrote a CA and {len(security.identities())} identities "
          f"({', '.join(security.identities())}) to {args.dir}: {len(written)} files; the "
          f"router's certificate names 127.0.0.1, localhost"
          + (f", {', '.join(hosts)}" if hosts else ""))
    print("copy the directory to every host except ca-key.pem, which signs new identities "
          "(the *-key.pem files are secrets)")
    return 0


def file_endpoints(path: str) -> tuple[str, ...]:
    """The router endpoints a zenoh config file listens on, () when it names none (zenoh's
    defaults show through where the file is silent)."""
    if not os.path.isfile(path):
        raise ValueError(f"zenoh config file {path!r} does not exist")
    got = bus.read_config_file(path).get_json("listen/endpoints")
    if got == zenoh.Config().get_json("listen/endpoints"):
        return ()
    raw = json.loads(got or "null")
    if isinstance(raw, dict):  # per mode
        raw = raw.get("router")
    return tuple(raw) if isinstance(raw, list) and raw else ()


def cmd_router(args: argparse.Namespace) -> int:
    """A standalone zenoh router (what `up` embeds), until Ctrl-C or SIGTERM. Its config file is
    zenohd's: `zenohd -c FILE` serves the same bus."""
    try:
        own = file_endpoints(args.zenoh_config) if args.zenoh_config and not args.listen else ()
    except ValueError as exc:
        raise CliError(str(exc)) from None
    # the file's endpoints when it names some and no --listen does (zenohd -c FILE), else ours
    listen = tuple(args.listen) or own or (("tls/" if args.certs else "tcp/")
                                           + bus.DEFAULT_ENDPOINT.split("/", 1)[1],)
    cfg = bus.BusConfig(mode="router", listen=listen, zenoh_config=args.zenoh_config,
                        certs=os.path.abspath(args.certs) if args.certs else None,
                        identity="router")
    if args.print_config:  # for a stock zenohd: zenohd -c FILE
        print(json.dumps(bus.config_dict(cfg), indent=2))
        return 0
    wide = [ep for ep in listen if not loopback(ep)]
    if wide and not args.certs and not args.insecure:
        raise CliError(f"--listen {wide[0]}: beyond the loopback the bus needs certificates "
                       "(--certs DIR from `roboinfant certs`); --insecure listens there "
                       "without them")
    try:
        cfg.validate()
        session = bus.open_session(cfg)
    except (ValueError, ConnectionError) as exc:
        raise CliError(str(exc)) from None
    stop = threading.Event()
    stop_signals = interruptible(stop)
    try:
        print(f"router {session.zid()} listening on {', '.join(cfg.listen)}"
              + (f" (config {cfg.zenoh_config})" if cfg.zenoh_config else ""), flush=True)
        stop.wait()
    finally:
        session.close()
        stop_signals.close()
    print("router stopped", flush=True)
    return 0


def add_parsers(sub) -> None:
    """This family's subcommands."""
    ct = sub.add_parser("certs", help="a CA and one certificate per identity (secured bus)")
    ct.add_argument("dir", help="directory to write ca.pem and <identity>.pem/-key.pem to")
    ct.add_argument("--hosts", action="append", default=[], metavar="ADDR[,ADDR...]",
                    help="addresses or names the router is reached at (beyond the loopback)")
    ct.add_argument("--days", type=at_least(1), default=365, help="validity (default 365)")
    ct.add_argument("--force", action="store_true", help="replace an existing CA")
    rt = sub.add_parser("router", help="a standalone zenoh router (zenohd-compatible config)")
    rt.add_argument("-l", "--listen", action="append", default=[],
                    help=f"endpoint to listen on (default {bus.DEFAULT_ENDPOINT}); repeatable")
    rt.add_argument("-c", "--zenoh-config", default=None,
                    help="zenoh JSON5 config file, as zenohd -c takes it")
    rt.add_argument("--certs", default=None, metavar="DIR",
                    help="certificate directory: mutual TLS and the robot's access control")
    rt.add_argument("--insecure", action="store_true",
                    help="listen beyond the loopback without certificates")
    rt.add_argument("--print-config", action="store_true",
                    help="print the settings this router adds (JSON, for zenohd -c) and exit")


HANDLERS: dict[str, Callable[[argparse.Namespace], int]] = {
    "router": cmd_router,
    "certs": cmd_certs,
}
