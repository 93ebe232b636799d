"""The step contract, and the one runner that puts any step on a node.

A step declares its ``inputs`` (one stream, or several that the runtime joins by frame) and its
``outputs``; ``step(inputs, now)`` fills its ``out`` outbox, and a step with timers has
``tick(now)``. A step that answers questions declares ``answers`` (queryable -> its handler of
the question's bytes and the time, which returns the reply); a step that waits on other services
declares ``watches`` and hears ``lives(missing, gone, now)`` before each tick and
``came_back(service, now)`` when one is back after it had gone. ``run_step`` subscribes (or
joins) the inputs, declares the queryables, follows the liveliness, calls the step with the
node's clock, flushes the outbox onto the outputs' publishers and returns the tick for the
node's spin. A step never touches the bus: its unit tests call it with messages and a time.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Protocol, TypeVar, runtime_checkable

from roboinfant.messages import msgs
from roboinfant.runtime.node_protocol import ServiceNode
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.runner import Runner

M = TypeVar("M", bound=msgs.Message)
Inputs = Mapping[str, msgs.Message]


@runtime_checkable
class Step(Protocol):
    """A service's behaviour between its input streams and its outbox."""

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    out: Outbox

    def __call__(self, inputs: Inputs, now: float) -> None:
        """Handle one frame's inputs (one message per input stream) at ``now`` (monotonic s)."""


@runtime_checkable
class TickingStep(Step, Protocol):
    """A step with timers: ``tick(now)`` runs every tick period, between its inputs."""

    def tick(self, now: float) -> None:
        """Check the step's timers at ``now``."""


@runtime_checkable
class AnsweringStep(Step, Protocol):
    """A step that answers queryables: ``answers[name](payload, now)`` is the reply."""

    answers: Mapping[str, Callable[[bytes, float], bytes]]


@runtime_checkable
class WatchingStep(TickingStep, Protocol):
    """A ticking step that waits on other services' liveliness (``watches``)."""

    watches: tuple[str, ...]

    def lives(self, missing: set[str], gone: set[str], now: float) -> None:
        """Before a tick: the watched services never seen alive, and those alive once and not
        now."""

    def came_back(self, service: str, now: float) -> None:
        """A watched service is alive again after it had gone (a restart)."""


def part(inputs: Inputs, stream: str, cls: type[M]) -> M:
    """The message of ``stream`` in ``inputs``, typed ``cls`` (TypeError if it is not one)."""
    msg = inputs[stream]
    if not isinstance(msg, cls):
        raise TypeError(f"{stream}: a {type(msg).__name__}, not a {cls.__name__}")
    return msg


def run_step(node: ServiceNode, step: Step, clock: Callable[[], float] = time.monotonic
             ) -> Callable[[], None] | None:
    """Put ``step`` on ``node``: its inputs subscribed (several: joined by frame), each call
    flushed onto its outputs; the node's tick when the step has one (else None)."""
    if not step.inputs:
        raise ValueError(f"{type(step).__name__} declares no inputs")
    runner = Runner(node, step.outputs, node.asker())

    def call(inputs: Inputs) -> None:
        step(inputs, clock())
        runner.flush(step.out)

    def answer(handler: Callable[[bytes, float], bytes], payload: bytes) -> bytes:
        reply = handler(payload, clock())
        runner.flush(step.out)
        return reply

    live = node.watch_liveliness() if isinstance(step, WatchingStep) else None
    if live is not None:
        for name in step.watches:
            live.on_return(name, lambda name=name: step.came_back(name, clock()))
    if len(step.inputs) == 1:
        (only,) = step.inputs
        node.subscribe(only, lambda msg: call({only: msg}))
    else:
        node.join(step.inputs, call)
    if isinstance(step, AnsweringStep):
        for name, handler in step.answers.items():
            node.queryable(name, lambda payload, h=handler: answer(h, payload))
    if not isinstance(step, TickingStep):
        return None

    def tick() -> None:
        now = clock()
        if live is not None:
            step.lives(live.missing(step.watches), live.gone(step.watches), now)
        step.tick(now)
        runner.flush(step.out)
    return tick
