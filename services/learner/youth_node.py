"""Learner adapter, youth mode: tracker/target and tracker/obstacles in (joined by frame by the
runtime); behavior/pursuit, behavior/avoid and learner/state out; sim/reset asked for the next
seeded room at each episode's end. The mode's step (``youth_step.YouthStep``) on the node."""

from __future__ import annotations

from roboinfant.learner.settings import LearnerConfig
from roboinfant.learner.youth_step import YouthStep
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def setup_youth(node: bus.Node, cfg: LearnerConfig) -> None:
    """Decide on each frame's target observation and obstacle candidates, joined by the
    runtime (each carries its frame's events), and propose."""
    run_step(node, YouthStep(cfg))
