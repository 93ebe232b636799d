"""Learner adapter: the mode's node. babble: tracker/flow in, behavior/babble out; pursuit
(``pursuit_node``) and youth (``youth_node``): the learned behaviours."""

from __future__ import annotations

from roboinfant import bus, msgs
from roboinfant.learner import pursuit
from roboinfant.learner.babble import Babbler
from roboinfant.learner.episodes import ZERO_VALUES
from roboinfant.learner.pursuit_node import setup_pursuit
from roboinfant.learner.settings import LearnerConfig
from roboinfant.learner.youth_node import setup_youth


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
    babbler = Babbler(hold=cfg.hold, seed=cfg.seed)
    pub = node.publisher("behavior/babble")

    def on_flow(flow: msgs.FlowField) -> None:
        pub.put(msgs.BehaviorProposal(t=flow.t, seq=0, frame_seq=flow.frame_seq,
                                      behavior="babble", action=babbler.next_action(),
                                      values=ZERO_VALUES, active=True))

    node.subscribe("tracker/flow", on_flow)
