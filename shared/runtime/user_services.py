"""A user's own service in a graph: ``[services.NAME] module = "pkg.mod"`` (or a file path)
names a module that holds a step, the streams it publishes and the messages they carry.

The module declares, with the public contract of ``roboinfant.api``:

- ``STEP``: the step's class, built from its config (``STEP(cfg)``), with class-level
  ``inputs`` and ``outputs``;
- ``Config`` (optional): a dataclass of its flags (``config.doc`` fields), as the five have;
- ``STREAMS``: what it publishes, each ``api.stream(name, message, doc)``;
- ``MESSAGES`` (optional): its own message types, ``api.message`` classes.

``add`` imports it, checks it and adds its streams, messages and identity to the tables, so that
every process that has added it (the launcher's children inherit ``ENV``) publishes, reads,
records and secures its streams as it does the five's. Every problem is one ``ValueError`` line
naming the module and what is wrong, before anything starts.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import json
import os
import sys
from dataclasses import dataclass
from types import ModuleType

from roboinfant.messages import msgs, topics

ENV = "ROBOINFANT_SERVICES"  # {"name": {"module": ..., "path": ...}}: what a child adds


@dataclass(frozen=True)
class Added:
    """A user's service as its module declared it."""

    name: str
    module: str  # as the graph named it: a dotted name or an absolute file path
    path: str  # a directory put on sys.path to import a dotted name ("": none needed)
    step: type
    config: type
    streams: tuple[topics.Stream, ...]
    messages: tuple[type, ...] = ()  # the message types its module added


ADDED: dict[str, Added] = {}


@dataclass(frozen=True)
class NoConfig:
    """A step with no flags of its own."""


def _import(module: str, path: str) -> ModuleType:
    """The module of a dotted name (``path`` put first on sys.path) or of a file path."""
    if module.endswith(".py") or os.sep in module:
        if not os.path.isfile(module):
            raise ValueError(f"module {module}: no such file")
        name = "roboinfant_user_" + os.path.splitext(os.path.basename(module))[0]
        spec = importlib.util.spec_from_file_location(name, module)
        if spec is None or spec.loader is None:
            raise ValueError(f"module {module}: not a Python file")
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
        return mod
    if path and path not in sys.path:
        sys.path.insert(0, path)
    return importlib.import_module(module)


def _declared(name: str, module: str, mod: ModuleType) -> tuple[type, type, tuple]:
    """The module's step class, config class and streams; ValueError naming what is missing."""
    step = getattr(mod, "STEP", None)
    if not isinstance(step, type):
        raise ValueError(f"module {module}: no STEP (the step's class) to run as {name}")
    for attr in ("inputs", "outputs"):
        value = getattr(step, attr, None)
        if not isinstance(value, tuple) or not all(isinstance(v, str) for v in value):
            raise ValueError(f"module {module}: {step.__name__}.{attr} is not declared as a "
                             "tuple of stream names on the class")
    if not step.inputs:
        raise ValueError(f"module {module}: {step.__name__} reads no stream")
    cfg = getattr(mod, "Config", NoConfig)
    if not dataclasses.is_dataclass(cfg):
        raise ValueError(f"module {module}: Config is not a dataclass")
    streams = getattr(mod, "STREAMS", ())
    if not isinstance(streams, tuple) or not all(isinstance(s, topics.Stream) for s in streams):
        raise ValueError(f"module {module}: STREAMS is not a tuple of api.stream(...)")
    return step, cfg, streams


def add(name: str, module: str, path: str = "") -> Added:
    """Import a user's module and add its service ``name`` to the tables (its messages, its
    streams, what it reads); ValueError naming what is wrong. Adding the same again is a no-op."""
    done = ADDED.get(name)
    if done is not None and (done.module, done.path) == (module, path):
        return done
    before = dict(msgs.MESSAGE_TYPES)
    try:
        added = _add(name, module, path)
    except BaseException:  # a module that failed leaves no message type of its own behind
        for tag in set(msgs.MESSAGE_TYPES) - set(before):
            msgs.unregister(msgs.MESSAGE_TYPES[tag])
        raise
    new = tuple(msgs.MESSAGE_TYPES[t] for t in set(msgs.MESSAGE_TYPES) - set(before))
    added = ADDED[name] = dataclasses.replace(added, messages=new)
    return added


def _add(name: str, module: str, path: str) -> Added:
    try:
        mod = _import(module, path)
    except ValueError:
        raise
    except Exception as exc:  # noqa: BLE001 (a user's module may raise anything on import)
        raise ValueError(f"module {module} of service {name} does not import: "
                         f"{type(exc).__name__}: {exc}") from None
    step, cfg, declared = _declared(name, module, mod)
    try:
        for cls in (*getattr(mod, "MESSAGES", ()), *(s.msg for s in declared)):
            msgs.register(cls)  # once each: the robot's own types and api.message's are in
        streams = tuple(dataclasses.replace(s, publisher=name) for s in declared)
        undeclared = [o for o in step.outputs if o not in {s.name for s in streams}]
        if undeclared:
            raise ValueError(f"{step.__name__} publishes {', '.join(undeclared)}, which its "
                             "module does not declare in STREAMS")
        topics.declare(name, streams, step.inputs)
    except ValueError as exc:
        raise ValueError(f"module {module} of service {name}: {exc}") from None
    return Added(name, module, path, step, cfg, streams)


def check_reads() -> None:
    """ValueError naming an added service's input that no service publishes (call once every
    service of the graph is added)."""
    for a in ADDED.values():
        for stream in a.step.inputs:
            if stream not in topics.BY_NAME:
                raise ValueError(f"module {a.module} of service {a.name}: it reads {stream!r}, "
                                 "which no service publishes")


def export() -> None:
    """Say in ``ENV`` what was added, for the processes this one starts."""
    os.environ[ENV] = json.dumps({a.name: {"module": a.module, "path": a.path}
                                  for a in ADDED.values()})


def add_from_env() -> None:
    """Add what ``ENV`` says (a launcher's child, or a tool started with it); ValueError
    naming a bad entry."""
    text = os.environ.get(ENV, "")
    if not text:
        return
    try:
        entries = json.loads(text)
        pairs = [(str(n), str(e["module"]), str(e.get("path", ""))) for n, e in entries.items()]
    except (ValueError, TypeError, KeyError, AttributeError):
        raise ValueError(f"{ENV} is not a map of name -> {{module, path}}: {text[:80]!r}") from None
    for name, module, path in pairs:
        add(name, module, path)


def forget(name: str) -> None:
    """Take an added service out of the tables again (its streams, identity and messages): a
    test's, so that what it added does not outlive it."""
    added = ADDED.pop(name, None)
    if added is None:
        return
    gone = {s.name for s in added.streams} | {f"{name}/health"}
    topics.STREAMS = tuple(s for s in topics.STREAMS if s.name not in gone)
    for stream in gone:
        topics.BY_NAME.pop(stream, None)
    topics.ADDED.pop(name, None)
    for cls in added.messages:
        msgs.unregister(cls)
