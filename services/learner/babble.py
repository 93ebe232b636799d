"""Babyhood's random wandering (§3.1): a random action of the 25, held for a few frames.

Actions are dealt from shuffled decks of all 25, so a short run still visits every action about
equally often (the averaged pmvf needs samples of each box).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.learner.episodes import ZERO_VALUES
from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part
from roboinfant.science.actions import N_ACTIONS


@dataclass
class Babbler:
    """Deals random actions from shuffled decks, each held for ``hold`` frames; seeded."""

    hold: int = 15
    seed: int = 0
    rng: np.random.Generator = field(init=False)
    action: int = field(init=False, default=-1)
    left: int = field(init=False, default=0)
    deck: list[int] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        if self.hold < 1:
            raise ValueError("hold must be >= 1 frame")
        self.rng = np.random.default_rng(self.seed)

    def next_action(self) -> int:
        """The action for the next frame (a new random one every ``hold`` frames)."""
        if self.left == 0:
            if not self.deck:
                self.deck = self.rng.permutation(N_ACTIONS).tolist()
            self.action = int(self.deck.pop())
            self.left = self.hold
        self.left -= 1
        return self.action


class BabbleStep:
    """Babyhood's step: tracker/flow in, one babble proposal per flow (per frame) out."""

    inputs, outputs = ("tracker/flow",), ("behavior/babble",)

    def __init__(self, hold: int = 15, seed: int = 0) -> None:
        self.babbler, self.out = Babbler(hold=hold, seed=seed), Outbox()

    def __call__(self, inputs: Inputs, now: float) -> None:
        """Propose the next random action for this flow's frame."""
        flow = part(inputs, "tracker/flow", msgs.FlowField)
        self.out.put("behavior/babble", msgs.BehaviorProposal(
            t=flow.t, seq=0, frame_seq=flow.frame_seq, behavior="babble",
            action=self.babbler.next_action(), values=ZERO_VALUES, active=True))
