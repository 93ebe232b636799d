"""world_sim adapter: motor/wheels in; camera/frame (with its causes), sim/truth, sim/event
out; sim/reset answered. World_sim's step (``step.SimStep``) on the step contract
(``step.SimOnBus``), run by the one runner."""

from __future__ import annotations

from collections.abc import Callable

from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step
from roboinfant.world_sim import exposure, physics
from roboinfant.world_sim.settings import WorldSimConfig
from roboinfant.world_sim.step import SimOnBus, SimStep


def warm(_cfg: WorldSimConfig) -> None:
    """Load the compiled kernels (before the first frame and step)."""
    physics.warm_up()
    exposure.warm_up()


def setup(node: bus.Node, cfg: WorldSimConfig) -> Callable[[], None] | None:
    """Build the sim; it starts once the services it waits for are alive."""
    warm(cfg)
    return run_step(node, SimOnBus(SimStep(cfg)))
