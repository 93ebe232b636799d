"""world_sim adapter: motor/wheels in; camera/frame (with its causes), sim/truth, sim/event
out; sim/reset. A runner round world_sim's step (``step.SimStep``)."""

from __future__ import annotations

import time
from collections.abc import Callable

from roboinfant.messages import msgs
from roboinfant.runtime import bus
from roboinfant.runtime.runner import Runner
from roboinfant.world_sim import exposure, physics
from roboinfant.world_sim.settings import WorldSimConfig
from roboinfant.world_sim.step import OUTPUTS, SimStep

START_PATIENCE = 60.0  # s to wait for the awaited services before starting without them


def warm(_cfg: WorldSimConfig) -> None:
    """Load the compiled kernels (before the first frame and step)."""
    physics.warm_up()
    exposure.warm_up()


def setup(node: bus.Node, cfg: WorldSimConfig) -> Callable[[], None]:
    """Build the sim; it starts once the services it waits for are alive."""
    warm(cfg)
    sim, runner = SimStep(cfg), Runner(node, OUTPUTS)
    live = node.watch_liveliness()
    since = time.monotonic()

    def on_wheels(cmd: msgs.WheelCommand) -> None:
        sim.wheels(cmd, time.monotonic())
        runner.flush(sim.out)

    def on_reset(payload: bytes) -> bytes:
        reply = sim.reset(payload, time.monotonic())
        runner.flush(sim.out)
        return reply

    for name in cfg.wait_for:  # the command path (a graph may lack some)
        live.on_return(name, lambda name=name: sim.came_back(name, time.monotonic()))
    node.subscribe("motor/wheels", on_wheels)
    node.queryable("sim/reset", on_reset)

    def tick() -> None:
        now = time.monotonic()
        if not sim.started:
            # both clocks: frame 0 carries the operator's one pointing at the target, which
            # a tracker not yet listening would never see (realtime pursuit never began)
            missing = live.missing(cfg.wait_for)
            if missing and now - since < START_PATIENCE:
                return
            if missing:
                node.log.warning("starting without %s", ", ".join(sorted(missing)))
            sim.start(now)
        else:  # the awaited services that were alive once and are not now
            sim.tick(now, live.gone(cfg.wait_for))
        runner.flush(sim.out)

    return tick
