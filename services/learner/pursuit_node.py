"""Learner adapter, pursuit mode: tracker/target in (each observation carries its frame's
events), behavior/pursuit and learner/state out, sim/reset asked at each episode's end. A
runner round the mode's step (``pursuit_step.PursuitStep``)."""

from __future__ import annotations

from roboinfant import bus, msgs
from roboinfant.learner.pursuit_step import OUTPUTS, PursuitStep
from roboinfant.learner.settings import LearnerConfig
from roboinfant.runner import Runner


def setup_pursuit(node: bus.Node, cfg: LearnerConfig) -> None:
    """The pursuit agent on the bus; episodes restarted through sim/reset (asked from a
    worker thread); the Q table written at close with --save."""
    step = PursuitStep(cfg)
    runner = Runner(node, OUTPUTS, node.asker())

    def on_target(obs: msgs.TargetObservation) -> None:
        step(obs)
        runner.flush(step.out)

    def save() -> None:
        if cfg.save:
            step.save(cfg.save)
            node.log.info("Q table written to %s", cfg.save)

    node.on_close(save)
    node.subscribe("tracker/target", on_target)
