"""Process graphs: which services a stage runs, with which flags (TOML files in compose/)."""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass, field

from roboinfant.topics import SERVICES

COMPOSE_DIRS = (os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                             "compose"),)


@dataclass(frozen=True)
class ServiceSpec:
    """One process of a graph: a service and its extra flags."""

    name: str
    args: tuple[str, ...] = ()


@dataclass(frozen=True)
class Graph:
    """A stage's process graph."""

    name: str
    description: str
    clock: str
    services: tuple[ServiceSpec, ...] = field(default_factory=tuple)
    path: str = ""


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
        if name not in SERVICES:
            raise ValueError(f"{path}: unknown service {name!r}; known: {', '.join(SERVICES)}")
        args = (body or {}).get("args", [])
        if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
            raise ValueError(f"{path}: services.{name}.args must be a list of strings")
        specs.append(ServiceSpec(name, tuple(args)))
    clock = data.get("clock", "lockstep")
    if clock not in ("lockstep", "realtime"):
        raise ValueError(f"{path}: clock must be lockstep or realtime")
    return Graph(name=str(data.get("name", os.path.basename(path))),
                 description=str(data.get("description", "")), clock=clock,
                 services=tuple(specs), path=path)
