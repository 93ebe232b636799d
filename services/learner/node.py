"""Learner adapter: the mode's node. babble: tracker/flow in, behavior/babble out; pursuit
(``pursuit_node``) and youth (``youth_node``): the learned behaviours."""

from __future__ import annotations

from roboinfant.learner import pursuit
from roboinfant.learner.babble import BabbleStep
from roboinfant.learner.pursuit_node import setup_pursuit
from roboinfant.learner.settings import LearnerConfig
from roboinfant.learner.youth_node import setup_youth
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def warm(cfg: LearnerConfig) -> None:
    """Load the compiled kernels of the learned behaviours (before the first decision)."""
    if cfg.mode in ("pursuit", "youth"):
        pursuit.warm_up()


def setup(node: bus.Node, cfg: LearnerConfig) -> None:
    """Declare the mode's streams."""
    warm(cfg)  # a late first decision would make a lockstep world hold a command
    if cfg.mode == "pursuit":
        return setup_pursuit(node, cfg)
    if cfg.mode == "youth":
        return setup_youth(node, cfg)
    run_step(node, BabbleStep(hold=cfg.hold, seed=cfg.seed))
