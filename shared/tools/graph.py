"""Process graphs: which services a stage runs, with which flags, on which host (TOML files in
compose/).

A graph may place services on named hosts (``[services.X] host = "b"``) and say where the
router listens (``[bus] router = "tcp/10.0.0.1:7447"``, run by ``router_host``'s ``up``). Then
``roboinfant up GRAPH --host b`` starts only host b's share; without ``--host`` the whole graph
runs on this machine, as a single-host graph does.
"""

from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass, field, replace

from roboinfant.messages.topics import SERVICES, STAND_INS

# the repository's compose/, beside shared/ (this file is shared/tools/graph.py)
COMPOSE_DIRS = (os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                              "..", "compose")),)


@dataclass(frozen=True)
class ServiceSpec:
    """One process of a graph: a service and its extra flags."""

    name: str
    args: tuple[str, ...] = ()
    host: str = ""  # "" : the router's host
    module: str = ""  # a user's module that holds the service's step ("": one of the five)
    path: str = ""  # the graph's directory, where a dotted module name is looked for first


@dataclass(frozen=True)
class Graph:
    """A stage's process graph."""

    name: str
    description: str
    clock: str
    services: tuple[ServiceSpec, ...] = field(default_factory=tuple)
    path: str = ""
    router: str = ""  # endpoint the router listens on and every host connects to ("": up's)
    router_host: str = ""  # the host whose `up` runs the router
    certs: str = ""  # certificate directory: TLS and access control ("": loopback, plain)

    @property
    def hosts(self) -> tuple[str, ...]:
        """The named hosts, the router's first."""
        named = [self.router_host] if self.router_host else []
        for s in self.services:
            if s.host and s.host not in named:
                named.append(s.host)
        return tuple(named)

    def share(self, host: str | None) -> Graph:
        """The part of the graph one host runs (None: all of it); ValueError naming a host the
        graph does not know."""
        if host is None:
            return self
        if host not in self.hosts:
            raise ValueError(f"{self.path}: no host {host!r} in the graph; its hosts: "
                             f"{', '.join(self.hosts) or '(none)'}")
        mine = tuple(s for s in self.services if (s.host or self.router_host) == host)
        return replace(self, services=mine)


def find_graph(name_or_path: str) -> str:
    """Path of a graph given a file path or a name in compose/ (``babyhood``)."""
    if os.path.isfile(name_or_path):
        return name_or_path
    for d in COMPOSE_DIRS:
        cand = os.path.join(d, name_or_path if name_or_path.endswith(".toml")
                            else f"{name_or_path}.toml")
        if os.path.isfile(cand):
            return cand
    raise ValueError(f"no process graph {name_or_path!r} (a file, or a name in compose/)")


def load_graph(name_or_path: str) -> Graph:
    """Read and check a process graph; ValueError with the file and the problem."""
    path = find_graph(name_or_path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    services = data.get("services")
    if not isinstance(services, dict) or not services:
        raise ValueError(f"{path}: needs a [services.<name>] table per service")
    specs = []
    for name, body in services.items():
        module = (body or {}).get("module", "")
        if not isinstance(module, str):
            raise ValueError(f"{path}: services.{name}.module must be a module name or a path")
        if not module and name not in SERVICES and name not in STAND_INS:
            raise ValueError(f"{path}: unknown service {name!r}; known: "
                             f"{', '.join((*SERVICES, *STAND_INS))} (or name a module: "
                             f"[services.{name}] module = \"pkg.mod\")")
        if module and (name in SERVICES or name in STAND_INS):
            raise ValueError(f"{path}: services.{name}: {name} is one of the robot's own "
                             "services; a user's module needs a name of its own")
        here = os.path.dirname(os.path.abspath(path))
        if module.endswith(".py") or "/" in module:
            module = os.path.normpath(os.path.join(here, module))
        args = (body or {}).get("args", [])
        if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
            raise ValueError(f"{path}: services.{name}.args must be a list of strings")
        host = (body or {}).get("host", "")
        if not isinstance(host, str) or (host and not _NAME.fullmatch(host)):
            raise ValueError(f"{path}: services.{name}.host must be a name (letters, digits, "
                             "-, _)")
        unknown = set(body or {}) - {"args", "host", "module"}
        if unknown:
            raise ValueError(f"{path}: services.{name}: unknown field(s) {', '.join(unknown)}")
        specs.append(ServiceSpec(name, tuple(args), host, module, here if module else ""))
    clock = data.get("clock", "lockstep")
    if clock not in ("lockstep", "realtime"):
        raise ValueError(f"{path}: clock must be lockstep or realtime")
    busd = data.get("bus", {})
    if not isinstance(busd, dict) or set(busd) - {"router", "router_host", "certs"}:
        raise ValueError(f"{path}: [bus] takes router, router_host and certs")
    router, router_host = str(busd.get("router", "")), str(busd.get("router_host", ""))
    hosts = [s.host for s in specs if s.host]
    if hosts and not router:
        raise ValueError(f"{path}: services are placed on hosts, so [bus] needs router = "
                         "\"tcp/ADDRESS:PORT\" (where the router listens)")
    if router and "/" not in router:
        raise ValueError(f"{path}: [bus] router {router!r} is not of the form tcp/HOST:PORT")
    if hosts and not router_host:
        router_host = hosts[0]
    certs = str(busd.get("certs", ""))
    if certs and not os.path.isabs(certs):
        certs = os.path.join(os.path.dirname(os.path.abspath(path)), certs)
    _add_modules(path, specs)
    return Graph(name=str(data.get("name", os.path.basename(path))),
                 description=str(data.get("description", "")), clock=clock,
                 services=tuple(specs), path=path, router=router, router_host=router_host,
                 certs=certs)


_NAME = re.compile(r"[A-Za-z0-9_-]+")


def _add_modules(path: str, specs: list[ServiceSpec]) -> None:
    """Import the graph's users' modules and add their services (user_services.add), then
    check that every stream they read is published; ValueError with the file and the problem,
    and ``ENV`` set for the processes the graph starts."""
    from roboinfant.runtime import user_services
    mine = [s for s in specs if s.module]
    if not mine:
        return
    before = set(user_services.ADDED)
    try:
        for s in mine:
            user_services.add(s.name, s.module, s.path)
        user_services.check_reads()
    except ValueError as exc:  # a graph that is refused adds nothing
        for name in set(user_services.ADDED) - before:
            user_services.forget(name)
        raise ValueError(f"{path}: {exc}") from None
    user_services.export()
