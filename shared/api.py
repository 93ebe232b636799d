"""The public contract of a user's own service: what a module named in a graph
(``[services.NAME] module = "pkg.mod"``) may import, and all it needs.

- the step protocol: ``Step``, ``TickingStep``, ``Inputs``, ``part``;
- the outbox a step fills: ``Outbox``;
- flags: ``option`` (a config dataclass field with its help);
- messages: ``Message``, ``message``, ``field``, and the robot's own types;
- streams: ``stream``;
- graphs: ``load_graph`` (a graph file: its users' modules added, checked);
- testing: ``FakeNode`` (the test double) with ``run_step``; and, outside this module because it
  imports every service, ``roboinfant.lab.local_bus.LocalBus`` (a lockstep graph in one process).

``docs/your-own-service.md`` shows each in use (``examples/bumper``). Names here keep their
meaning from release to release; everything else in the package may move.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeVar

from roboinfant.messages import topics
from roboinfant.messages.msgs import (
    Action,
    BehaviorProposal,
    FlowField,
    Frame,
    Message,
    ObstacleCandidates,
    TargetObservation,
    WheelCommand,
    field_spec,
    register,
)
from roboinfant.runtime.config import doc as option
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, Step, TickingStep, part, run_step
from roboinfant.runtime.testing import FakeNode
from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.tools.graph import load_graph

__all__ = ["Action", "BehaviorProposal", "FakeNode", "FlowField", "Frame", "Inputs",
           "Message", "N_ACTIONS", "ObstacleCandidates", "Outbox", "STOP_ACTION", "Step",
           "TargetObservation", "TickingStep", "WheelCommand", "field", "load_graph", "message",
           "option", "part", "run_step", "stream"]

M = TypeVar("M", bound=type)
field = field_spec


def message(cls: M) -> M:
    """A user's message type: ``cls`` (a ``Message`` subclass with its own ``TYPE`` and fields
    declared with ``field``) made a frozen dataclass and added to the codec, so that it crosses
    the bus, is recorded with its JSON schema and shown by ``echo`` and Foxglove."""
    made = dataclass(frozen=True)(cls)
    register(made)
    return made


def stream(name: str, msg: type[Message], doc: str, *, subscribers: tuple[str, ...] = (),
           kind: str = "data") -> topics.Stream:
    """A stream the module's service publishes: its ``name`` (``part/part``), the type it
    carries, what it holds; ``subscribers``: the robot's services that read it (the arbiter
    for a ``behavior/NAME`` proposal); ``kind``: data (every message matters) or control."""
    if kind not in ("data", "control"):
        raise ValueError(f"stream {name!r}: kind {kind!r} is not data or control")
    return topics.Stream(name, msg, "", tuple(subscribers), kind, doc)

