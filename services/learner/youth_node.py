"""Learner adapter, youth mode: tracker/target and tracker/obstacles in (joined by frame by the
runtime); behavior/pursuit, behavior/avoid and learner/state out; sim/reset asked for the next
seeded room at each episode's end. A runner round the mode's step (``youth_step.YouthStep``)."""

from __future__ import annotations

from roboinfant import bus, msgs
from roboinfant.learner.settings import LearnerConfig
from roboinfant.learner.youth_step import INPUTS, OUTPUTS, YouthStep
from roboinfant.runner import Runner


def setup_youth(node: bus.Node, cfg: LearnerConfig) -> None:
    """Decide on each frame's target observation and obstacle candidates, joined by the
    runtime (each carries its frame's events), and propose."""
    step = YouthStep(cfg)
    runner = Runner(node, OUTPUTS, node.asker())

    def on_frame(parts: dict[str, msgs.Message]) -> None:
        step(parts)
        runner.flush(step.out)

    node.join(INPUTS, on_frame)
