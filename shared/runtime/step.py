"""The step contract, and the one runner that puts any step on a node.

A step declares its ``inputs`` (one stream, or several that the runtime joins by frame) and its
``outputs``; ``step(inputs, now)`` fills its ``out`` outbox, and a step with timers has
``tick(now)``. A step that answers questions declares ``answers`` (queryable -> its handler of
the question's bytes and the time, which returns the reply); a step that waits on other services
declares ``watches`` and hears ``lives(missing, gone, now)`` before each tick and
``came_back(service, now)`` when one is back after it had gone. A step with no input stream
is fed by a source of its own (``SourceStep``, the camera): the runner pulls it on a thread.
``run_step`` subscribes (or joins) the inputs, declares the queryables, follows the
liveliness, calls the step with the node's clock, flushes the outbox onto the outputs'
publishers and returns the tick for the node's spin. A step never touches the bus: its unit
tests call it with messages and a time.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Protocol, TypeVar, runtime_checkable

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


@runtime_checkable
class SourceStep(Protocol):
    """A step fed by a source of its own, not by streams (the camera): it declares no
    ``inputs``; ``pull(stop)`` yields what the source reads (I/O, at the source's pace) and
    ``take(item, now)`` fills the outbox from each item."""

    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    out: Outbox
    watches: tuple[str, ...]

    def pull(self, stop: threading.Event) -> Iterator[Any]:
        """What the source reads, until ``stop`` is set or the source ends (its work done)."""

    def take(self, item: Any, now: float) -> None:
        """Fill the outbox from one item of the source at ``now``."""


def part(inputs: Inputs, stream: str, cls: type[M]) -> M:
    """The message of ``stream`` in ``inputs``, typed ``cls`` (TypeError if it is not one)."""
    msg = inputs[stream]
    if not isinstance(msg, cls):
        raise TypeError(f"{stream}: a {type(msg).__name__}, not a {cls.__name__}")
    return msg


def run_step(node: ServiceNode, step: Step, clock: Callable[[], float] = time.monotonic
             ) -> Callable[[], None] | None:
    """Put ``step`` on ``node``: its inputs subscribed (several: joined by frame), each call
    flushed onto its outputs; the node's tick when the step has one (else None). A source step
    runs its source on a thread of its own (``run_source``)."""
    if isinstance(step, SourceStep) and not step.inputs:
        run_source(node, step, clock)
        return None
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


def run_source(node: ServiceNode, step: SourceStep,
               clock: Callable[[], float] = time.monotonic) -> threading.Thread:
    """Run ``step``'s source on a thread: once the services it ``watches`` are alive (60 s at
    most, then it starts without them, in one line), each item it pulls is handed to the step
    as the node's handlers run and flushed onto its outputs; a step that raises is logged and
    the source goes on. A source that ends by itself ends the service's work (``finished``);
    the thread is joined when the node closes."""
    runner = Runner(node, step.outputs, node.asker())
    live = node.watch_liveliness()

    def take(item: Any) -> None:
        try:
            step.take(item, clock())
        except Exception as exc:  # a bad picture, say: logged, and the next one comes
            step.out.take()
            node.bad_log.warning("source", f"{node.service}: its step failed on an item of "
                                 f"its source: {exc!r}")
            return
        runner.flush(step.out)

    def run() -> None:
        missing = live.wait(step.watches, timeout=60.0, stop=node.stop_event)
        if node.stop_event.is_set():
            return
        if missing:
            node.log.warning("starting without %s", ", ".join(sorted(missing)))
        for item in step.pull(node.stop_event):
            node.locked(lambda item=item: take(item))
        if not node.stop_event.is_set():  # the source ended: the work is done
            node.finished = True
            node.stop_event.set()

    thread = threading.Thread(target=run, daemon=True, name=f"{node.service}-source")
    thread.start()
    node.on_close(lambda: thread.join(timeout=2.0))
    return thread
