"""The step contract, and the one runner that puts any step on a node.

A step declares its ``inputs`` (one stream, or several that the runtime joins by frame) and its
``outputs``; ``step(inputs, now)`` fills its ``out`` outbox, and a step with timers has
``tick(now)``. ``run_step`` subscribes (or joins) the inputs, calls the step with the node's
clock, flushes the outbox onto the outputs' publishers and returns the tick for the node's spin.
A step never touches the bus: its unit tests call it with messages and a time.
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

    if len(step.inputs) == 1:
        (only,) = step.inputs
        node.subscribe(only, lambda msg: call({only: msg}))
    else:
        node.join(step.inputs, call)
    if not isinstance(step, TickingStep):
        return None

    def tick() -> None:
        step.tick(clock())
        runner.flush(step.out)
    return tick
