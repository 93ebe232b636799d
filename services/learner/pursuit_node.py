"""Learner adapter, pursuit mode: tracker/target in (each observation carries its frame's
events), behavior/pursuit and learner/state out, sim/reset asked at each episode's end. The
mode's step (``pursuit_step.PursuitStep``) on the node."""

from __future__ import annotations

from roboinfant.learner.pursuit_step import PursuitStep
from roboinfant.learner.settings import LearnerConfig
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def setup_pursuit(node: bus.Node, cfg: LearnerConfig) -> None:
    """The pursuit agent on the bus; episodes restarted through sim/reset (asked from a
    worker thread); the Q table written at close with --save."""
    step = PursuitStep(cfg)

    def save() -> None:
        if cfg.save:
            step.save(cfg.save)
            node.log.info("Q table written to %s", cfg.save)

    node.on_close(save)
    run_step(node, step)
