"""Learner adapter: tracker/flow in, behavior/<mode> proposals out."""

from __future__ import annotations

import numpy as np

from roboinfant import bus, msgs
from roboinfant.learner.babble import Babbler
from roboinfant.learner.core import LearnerConfig

ZERO_VALUES = np.zeros(25, np.float32)


def setup(node: bus.Node, cfg: LearnerConfig) -> None:
    """Babble: one random-wandering proposal per flow field."""
    babbler = Babbler(hold=cfg.hold, seed=cfg.seed)
    pub = node.publisher("behavior/babble")

    def on_flow(flow: msgs.FlowField) -> None:
        pub.put(msgs.BehaviorProposal(t=flow.t, seq=0, frame_seq=flow.frame_seq,
                                      behavior="babble", action=babbler.next_action(),
                                      values=ZERO_VALUES, active=True))

    node.subscribe("tracker/flow", on_flow)
