"""The arbiter as a step: each frame's proposals of the configured behaviours, joined by the
runtime (one proposal each, by frame), decided by subsumption (§5) into arbiter/action.

No bookkeeping of its own: the runtime's join holds a frame until every behaviour has proposed
(and drops frames whose proposals never all came, or that a restarted world_sim left behind),
and the bus drops a publisher's repeated message before it arrives."""

from __future__ import annotations

from roboinfant.arbiter.core import ArbiterConfig, subsume
from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part


class ArbiterStep:
    """behavior/<name> for each configured behaviour in, arbiter/action out."""

    outputs = ("arbiter/action",)

    def __init__(self, cfg: ArbiterConfig) -> None:
        self.priority, self.out = tuple(cfg.priority), Outbox()
        self.inputs = tuple(f"behavior/{name}" for name in self.priority)

    def __call__(self, inputs: Inputs, now: float) -> None:
        """Decide one frame from every behaviour's proposal for it."""
        props = {name: part(inputs, f"behavior/{name}", msgs.BehaviorProposal)
                 for name in self.priority}
        action, source = subsume(self.priority, {n: (p.action, p.active)
                                                 for n, p in props.items()})
        first = props[self.priority[0]]
        t = max(p.t for p in props.values())
        self.out.put("arbiter/action", msgs.Action(t=t, seq=0, frame_seq=first.frame_seq,
                                                   action=action, source=source))
