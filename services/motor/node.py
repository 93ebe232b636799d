"""Motor adapter: the motor's step (``step.MotorStep``) on the node; its watchdog is the step's
tick, in realtime only."""

from __future__ import annotations

from collections.abc import Callable

from roboinfant.motor.core import MotorConfig
from roboinfant.motor.step import MotorStep
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def setup(node: bus.Node, cfg: MotorConfig) -> Callable[[], None] | None:
    """Turn each action into wheel velocities; in realtime, stop when actions stop coming."""
    tick = run_step(node, MotorStep(cfg))
    return tick if cfg.clock == "realtime" else None
