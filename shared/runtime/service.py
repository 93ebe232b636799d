"""The common main of every service: flags from its config dataclass, logging, the node's life."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from typing import Any

from roboinfant.runtime import bus, claim, config, user_services

Setup = Callable[[bus.Node, Any], Callable[[], None] | None]
EXIT_ALREADY_RUNNING = 3  # another instance of the service is alive: this one did not start
EXIT_CONFIG = 2  # its flags or the files they name are bad: a restart would fail the same way
EXIT_REPLACED = 4  # another instance took over (--replace): not to be restarted
EXIT_FINISHED = 5  # its work is done (a camera's file ended): not to be restarted
EXIT_DISMISSED = 6  # a standby the launcher dismissed before it ran: no crash of the service
# set by the launcher for a service's warm standby process: the pipe it says "warm" on
STANDBY = "ROBOINFANT_STANDBY"


def parser_for(service: str, cfg_cls: type) -> argparse.ArgumentParser:
    """An argument parser with the service's config flags and the bus flags."""
    p = argparse.ArgumentParser(prog=f"roboinfant run {service}",
                                description=(cfg_cls.__doc__ or "").strip())
    config.add_arguments(p, cfg_cls)
    bus.add_bus_arguments(p)
    p.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING or ERROR")
    p.add_argument("--replace", action="store_true",
                   help="take over from this service if it is already alive on the bus")
    return p


def wait_for_go(ready_fd: int | None) -> bool:
    """In a warm standby process (the launcher's, ``STANDBY`` set): say on ``ready_fd`` that it
    is imported and warmed, then wait for the launcher's word to take over a service that died;
    False when the launcher closed its stdin instead (not needed any more). Only stdin decides:
    a launcher that handed this standby a restart before it was warm has stopped listening on
    ``ready_fd`` already, and its "go" is waiting on stdin."""
    if ready_fd is not None:
        try:
            os.write(ready_fd, b"warm")
        except OSError:  # nobody listens any more: handed a restart early, or dismissed
            pass
        finally:
            os.close(ready_fd)
    line = sys.stdin.readline()
    return line.strip() == "go"


def run_service(service: str, cfg_cls: type, setup: Setup, argv: list[str] | None = None,
                tick_period: float = 0.05, stands_in: str | None = None,
                warm: Callable[[Any], None] | None = None) -> int:
    """Parse flags, open the node, let ``setup`` declare everything, then spin until stopped;
    ``stands_in``: the service whose place it takes on the bus (its identity, token, streams:
    the camera is world_sim's); ``warm(cfg)``: what a standby process does before it waits
    (loading compiled kernels), so that a restart from it starts at once."""
    args = parser_for(service, cfg_cls).parse_args(argv)
    bus.setup_logging(service, args.log_level)
    try:
        user_services.add_from_env()  # a graph's added services: their streams and messages
        cfg = config.from_args(cfg_cls, args)
        bus_cfg = bus.bus_config_from_args(args, identity=stands_in or service)
    except (ValueError, TypeError) as exc:
        print(f"roboinfant {service}: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    standby = os.environ.pop(STANDBY, None)
    if standby is not None:
        if warm is not None:
            warm(cfg)
        if not wait_for_go(int(standby) if standby.isdigit() else None):
            return EXIT_DISMISSED
    node = bus.Node(stands_in or service, bus_cfg)
    node.install_signal_handlers()
    node.log.info("config %s", config.describe(cfg))
    try:
        with node:
            node.claim(replace=args.replace)
            try:
                tick = setup(node, cfg)
            except ValueError as exc:  # a bad input file named in its flags: one line
                print(f"roboinfant {service}: {exc}", file=sys.stderr)
                return EXIT_CONFIG
            node.announce()
            node.spin(tick=tick, tick_period=tick_period)
    except claim.AlreadyRunning as exc:
        print(f"roboinfant {service}: {exc}", file=sys.stderr)
        return EXIT_ALREADY_RUNNING
    except ConnectionError as exc:
        print(f"roboinfant {service}: {exc}", file=sys.stderr)
        return 1
    finally:
        node.close()  # also when the session never opened: the signal handlers go back
    node.log.info("stopped")
    if node.replaced:
        return EXIT_REPLACED
    return EXIT_FINISHED if node.finished else 0
