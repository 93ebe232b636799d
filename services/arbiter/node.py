"""Arbiter adapter: behavior/<name> proposals in, arbiter/action out."""

from __future__ import annotations

from roboinfant import bus, msgs
from roboinfant.arbiter.core import ArbiterConfig, Subsumption


def setup(node: bus.Node, cfg: ArbiterConfig) -> None:
    """Subscribe to every configured behaviour; publish each frame's decision."""
    arb = Subsumption(cfg.priority)
    pub = node.publisher("arbiter/action")

    def on_proposal(p: msgs.BehaviorProposal) -> None:
        d = arb.propose(p.behavior, p.frame_seq, p.action, p.active, p.t)
        if d is not None:
            pub.put(msgs.Action(t=d.t, seq=0, frame_seq=d.frame_seq, action=d.action,
                                source=d.source))

    for name in cfg.priority:
        node.subscribe(f"behavior/{name}", on_proposal)
    # a restarted world_sim counts its frames from 0 again: its new token says so
    node.watch_liveliness().on_return("world_sim", lambda: node.locked(arb.reset))
